"""TCP peers for the --scheduler tests, each a real process: `python -m tests.runs.peers MODE` listens on
127.0.0.1, prints its port and serves for at most LIFETIME_S seconds.

Modes: silent (accepts and never speaks), http (answers any request as a web server), huge (sends a Dask frame
header announcing 2**40 bytes, then waits), garbage (answers everything with 0xff bytes), scheduler (a real Dask
scheduler; it prints its address instead).
"""

from __future__ import annotations

import socket
import struct
import sys
import threading
import time

LIFETIME_S = 30.0


def _serve(conn: socket.socket, mode: str) -> None:
    try:
        if mode == "http":
            conn.recv(65536)
            conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain\r\nContent-Length: 3\r\n\r\nno\n")
        elif mode == "huge":
            conn.sendall(struct.pack("<Q", 1 << 40))
        elif mode == "garbage":
            end = time.monotonic() + LIFETIME_S
            while time.monotonic() < end and conn.recv(65536):
                conn.sendall(b"\xff" * 4096)
        time.sleep(LIFETIME_S)
    except OSError:
        pass


def _listen(mode: str) -> None:
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(LIFETIME_S)
    print(server.getsockname()[1], flush=True)
    end = time.monotonic() + LIFETIME_S
    while time.monotonic() < end:
        try:
            conn, _ = server.accept()
        except OSError:
            break
        threading.Thread(target=_serve, args=(conn, mode), daemon=True).start()


def _scheduler() -> None:
    import asyncio

    from distributed import Scheduler

    async def main() -> None:
        async with Scheduler(host="127.0.0.1", port=0, dashboard_address=None) as scheduler:
            print(scheduler.address, flush=True)
            await asyncio.sleep(LIFETIME_S)

    asyncio.run(main())


if __name__ == "__main__":
    mode = sys.argv[1]
    _scheduler() if mode == "scheduler" else _listen(mode)
