"""Ask an address whether it is a Dask scheduler, in a child process: `python -m dgrasp.runs.scheduler_probe ADDR
TIMEOUT_S`. Prints one JSON line, {"type": ..., "n_workers": ...} from the scheduler's `identity`, or
{"error": "..."}; preflight.check_scheduler runs it and reads that line.

The peer is not trusted: Dask's wire format starts each message with a 64-bit length and allocates it before
reading, so a peer that is not a scheduler can make the reader ask for terabytes. The probe caps its own address
space (PROBE_MEMORY_BYTES) so such a length fails at once as a MemoryError, bounds the Dask handshake and the
`identity` call by TIMEOUT_S together (Dask's own connect does not time its handshake), and is killed by its parent
if it outlives that. It imports distributed only, never the rest of dgrasp.
"""

from __future__ import annotations

import asyncio
import json
import resource
import sys

PROBE_MEMORY_BYTES = 1 << 30  # the probe's address space (bytes): ~0.2 GB after importing distributed


def _limit_memory(limit: int = PROBE_MEMORY_BYTES) -> None:
    """Cap this process's address space at `limit` bytes (never above the limit it already has)."""
    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = limit if hard == resource.RLIM_INFINITY else min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


async def _identity(address: str, timeout: float) -> dict:
    """The `identity` reply of the Dask server at `address`: connect, handshake and ask, all within `timeout` s."""
    from distributed.comm import connect
    from distributed.security import Security

    args = Security().get_connection_args("client")  # TLS settings from the Dask config, as a Client would use
    comm = await connect(address, timeout=timeout, **args)
    try:
        await comm.write({"op": "identity", "n_workers": 0, "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def probe(address: str, timeout: float) -> dict:
    """{"type", "n_workers"} of the Dask server at `address`, or {"error": why}, within `timeout` s (plus the
    import of distributed)."""
    try:
        import distributed.comm  # noqa: F401  (imported before the clock starts: a cold import can take seconds)
    except ImportError as exc:
        return {"error": f"distributed does not import ({exc})"}

    async def bounded() -> dict:
        return await asyncio.wait_for(_identity(address, timeout), timeout)

    try:
        reply = asyncio.run(bounded())
    except (TimeoutError, asyncio.TimeoutError):
        return {"error": f"no Dask handshake within {timeout:g} s"}
    except MemoryError:
        return {"error": "it sent a message header announcing more data than a Dask handshake holds"}
    except Exception as exc:  # anything a foreign protocol makes Dask's reader raise
        text = str(exc).strip().splitlines()
        return {"error": f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__}
    if not isinstance(reply, dict):
        return {"error": f"it answered identity with a {type(reply).__name__}, not a Dask reply"}
    kind = reply.get("type")
    return {"type": kind if isinstance(kind, str) else None, "n_workers": reply.get("n_workers")}


def main(argv: list[str]) -> int:
    address, timeout = argv[0], float(argv[1])
    try:
        _limit_memory()
        result = probe(address, timeout)
    except MemoryError:
        result = {"error": "it sent a message header announcing more data than a Dask handshake holds"}
    print(json.dumps(result, default=str), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
