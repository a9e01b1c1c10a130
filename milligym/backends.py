"""Where the long jobs run: in this process (``local``) or on a Ray cluster (``ray``).

A :class:`Backend` maps a pure, picklable function over a list of *chunks* (each chunk a
batch of lanes for the batched kernel, or a batch of episodes) and returns the results in
the chunk order, whatever order they finish in. A chunk's result depends only on its
payload, so both backends give identical results for the same inputs.

``gait_map``, ``calibrate``, ``validate`` and ``evaluate.py`` share the command-line switch
``--backend local|ray`` (plus ``--ray-address`` and ``--ray-cpus``), added by
:func:`add_backend_arguments` and resolved by :func:`backend_from_args`.

On Ray (the optional extra ``pip install 'milligym[scale]'``) every chunk is one task
with ``num_cpus=1`` running the serial kernel (numba's threads would oversubscribe the
worker's core); a task whose worker process dies is resubmitted by Ray up to
``max_retries`` times, and the progress bar advances as chunks come back. Without an
address a local cluster with this machine's cores is started (and shut down by
:meth:`RayBackend.close`); ``--ray-address auto`` joins the cluster of ``ray start``.
Every node needs milligym installed at the same version, and files named in a payload
(saved models) must be readable there.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

BACKENDS = ("local", "ray")


class Backend:
    """Runs a function on every payload; results in payload order. ``with backend:``
    closes it at the end. Subclasses implement :meth:`_run`."""

    name: str
    #: whether the batched kernel may use numba's threads inside one chunk
    parallel_chunks: bool

    def map(
        self,
        fn: Callable[[Any], Any],
        payloads: Sequence[Any],
        weights: Sequence[int] | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """``[fn(p) for p in payloads]``; ``progress(weight)`` as each one finishes
        (weights default to 1 per payload)."""
        if weights is None:
            weights = [1] * len(payloads)
        weights = list(weights)
        if len(weights) != len(payloads):
            raise ValueError(f"{len(weights)} weights for {len(payloads)} payloads")
        return self._run(fn, payloads, weights, progress or (lambda weight: None))

    def _run(
        self,
        fn: Callable[[Any], Any],
        payloads: Sequence[Any],
        weights: list[int],
        progress: Callable[[int], None],
    ) -> list[Any]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalBackend(Backend):
    """Chunks one after another in this process.

    Args:
        parallel: run each chunk's lanes on numba's threads (else the serial kernel,
            which a cold numba cache compiles anyway for single simulations).
    """

    name = "local"

    def __init__(self, parallel: bool = True) -> None:
        self.parallel_chunks = bool(parallel)

    def _run(self, fn, payloads, weights, progress) -> list[Any]:
        results = []
        for payload, weight in zip(payloads, weights):
            results.append(fn(payload))
            progress(weight)
        return results

    def __repr__(self) -> str:
        return f"LocalBackend(parallel={self.parallel_chunks})"


class RayBackend(Backend):
    """One Ray task per chunk on a local or remote Ray cluster.

    Args:
        address: cluster address (``"auto"`` for the one ``ray start`` runs here,
            ``"ray://host:10001"`` for a remote one); ``None`` starts a local cluster.
        num_cpus: cores of a cluster started here (default: all of this machine's).
        max_retries: resubmissions of a chunk whose worker died (Ray's system failures;
            an exception raised by the chunk itself is not retried, it is re-raised).
    """

    name = "ray"
    parallel_chunks = False

    def __init__(
        self, address: str | None = None, num_cpus: int | None = None, max_retries: int = 3
    ) -> None:
        ray = require_ray()
        if num_cpus is not None and (
            isinstance(num_cpus, bool) or not isinstance(num_cpus, int) or num_cpus < 1
        ):
            raise ValueError(f"num_cpus must be a positive integer or None, got {num_cpus!r}")
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f"max_retries must be a non-negative integer, got {max_retries!r}")
        if address is not None and num_cpus is not None:
            raise ValueError(
                "num_cpus only applies to a cluster started here; it cannot be combined "
                f"with address={address!r}"
            )
        self.max_retries = max_retries
        self._started = False
        if ray.is_initialized() and (address is not None or num_cpus is not None):
            raise ValueError(
                "Ray is already running in this process; address / num_cpus only apply "
                f"when a backend starts or joins a cluster (got address={address!r}, "
                f"num_cpus={num_cpus!r}); call ray.shutdown() first or pass neither"
            )
        if not ray.is_initialized():
            try:
                ray.init(
                    # "local" always starts a fresh cluster (never a stale `ray start` one)
                    address="local" if address is None else address,
                    num_cpus=num_cpus,
                    include_dashboard=False,
                    logging_level="ERROR",
                    log_to_driver=False,
                )
            except ConnectionError as error:
                raise ValueError(
                    f"cannot connect to the Ray cluster at {address!r}: {error}"
                ) from None
            self._started = True
        self._ray = ray

    @property
    def cpus(self) -> int:
        """Cores the cluster offers."""
        return int(self._ray.cluster_resources().get("CPU", 0))

    def _run(self, fn, payloads, weights, progress) -> list[Any]:
        ray = self._ray
        task = ray.remote(num_cpus=1, max_retries=self.max_retries, retry_exceptions=False)(_call)
        function = ray.put(fn)
        refs = [task.remote(function, payload) for payload in payloads]
        where = {ref: k for k, ref in enumerate(refs)}
        results: list[Any] = [None] * len(refs)
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    k = where[ref]
                    results[k] = _unwrap(ray, ref)
                    progress(weights[k])
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        return results

    def close(self) -> None:
        """Shut down the cluster if this backend started it."""
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
        self._started = False

    def __repr__(self) -> str:
        return f"RayBackend(max_retries={self.max_retries})"


def _call(fn: Callable[[Any], Any], payload: Any) -> Any:
    """A Ray task: ``fn(payload)`` (any picklable callable, lambdas and builtins too)."""
    return fn(payload)


def _unwrap(ray: Any, ref: Any) -> Any:
    """The task's value; a chunk's own exception is re-raised as its original type."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as error:
        cause = error.cause if getattr(error, "cause", None) is not None else None
        if isinstance(cause, Exception):
            raise cause from error  # the chained RayTaskError carries the remote traceback
        raise


def require_ray() -> Any:
    """Import Ray or say how to install it."""
    try:
        import ray
    except ImportError:
        raise ImportError(
            "the ray backend needs Ray: pip install 'milligym[scale]' "
            "(or use --backend local, the default)"
        ) from None
    return ray


def make_backend(
    name: str | Backend | None = "local",
    address: str | None = None,
    num_cpus: int | None = None,
) -> Backend:
    """``"local"``, ``"ray"`` (with ``address`` / ``num_cpus``) or an existing backend."""
    if name is None:
        name = "local"
    if not isinstance(name, str):
        if isinstance(name, type):
            raise TypeError(
                f"backend must be an instance, not the class {name.__name__}; "
                f"e.g. {name.__name__}() or one of {BACKENDS}"
            )
        if isinstance(name, Backend):
            return name
        raise TypeError(f"backend must be one of {BACKENDS} or a Backend, got {name!r}")
    if name == "local":
        if address is not None or num_cpus is not None:
            raise ValueError(
                "--ray-address / --ray-cpus need --backend ray "
                f"(got address={address!r}, num_cpus={num_cpus!r})"
            )
        return LocalBackend()
    if name == "ray":
        return RayBackend(address=address, num_cpus=num_cpus)
    raise ValueError(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}")


@contextmanager
def using_backend(backend: str | Backend | None) -> Iterator[Backend]:
    """:func:`make_backend`, closing at exit only a backend made here from a name."""
    made = backend is None or isinstance(backend, str)
    runner = make_backend(backend)
    try:
        yield runner
    finally:
        if made:
            runner.close()


def add_backend_arguments(parser: Any) -> None:
    """The shared ``--backend``, ``--ray-address`` and ``--ray-cpus`` options."""
    group = parser.add_argument_group("where to run")
    group.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: this process (default); ray: chunks as Ray tasks (pip install "
        "'milligym[scale]')",
    )
    group.add_argument(
        "--ray-address",
        default=None,
        help="existing Ray cluster ('auto' for the one `ray start` runs here); default: "
        "start a local cluster",
    )
    group.add_argument(
        "--ray-cpus",
        type=int,
        default=None,
        help="cores of a local Ray cluster (default: all)",
    )


def backend_from_args(args: Any, parser: Any) -> Backend:
    """The backend the parsed options ask for; a bad choice, or Ray missing, ends the
    program through ``parser.error`` (exit status 2, the message names the value)."""
    try:
        return make_backend(args.backend, args.ray_address, args.ray_cpus)
    except (ValueError, ImportError) as error:
        parser.error(str(error))
        raise  # parser.error exits; this only keeps type checkers informed
