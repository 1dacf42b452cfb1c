"""The transports QEMU offers the processor-in-the-loop link, side by side: the echo image
(firmware/pil/link_echo.c, target dq_link_echo) under ``qemu-system-arm -M netduinoplus2
-icount shift=0,sleep=off`` answers a 152-byte frame with a 160-byte one after 12 000
instructions of work; this side times the round trips (median, mean, 90th percentile) for

- ``uart_poll``: USART1 on a chardev socket, the image polling RXNE;
- ``uart_irq``: the same, reception by the RXNE interrupt with WFI (deltaquad.sim.mcu's
  ``uart`` link);
- ``console``: the semihosting console on a chardev socket (``-semihosting-config
  chardev=``), SYS_READC a byte, SYS_WRITE0 the reply;
- ``tt``: SYS_READ / SYS_WRITE on ``:tt``, QEMU's standard input and output on a socket
  pair (deltaquad.sim.mcu's ``semihost`` link).

A transport whose emulator stops answering (no reply within 5 s) is started again, up to
``--starts`` times, and the stalls are counted. Prints the load average with each.

    cmake --build build/firmware --target dq_link_echo
    .venv/bin/python benchmarks/pil_links.py [--trips 300] [--uart-trips 50] [--image build/firmware/dq_link_echo.elf]
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: (transport, -icount): the console also with the emulated CPU's sleep on (it can stall without)
RUNS = (("uart_poll", "shift=0,sleep=off"), ("uart_irq", "shift=0,sleep=off"), ("console", "shift=0,sleep=off"),
        ("console", "shift=0"), ("tt", "shift=0,sleep=off"))
QEMU = ["qemu-system-arm", "-M", "netduinoplus2", "-display", "none", "-monitor", "none"]


def trips(image: Path, link: str, icount: str, n: int, timeout_s: float = 5.0) -> dict:
    """n round trips over one transport: their times [s] sorted, the load average around them;
    ``stalled``: the trips done when no reply came within ``timeout_s``."""
    d = tempfile.TemporaryDirectory(prefix="dq_links_")
    path = os.path.join(d.name, "s")
    listen = None
    stdin = stdout = subprocess.DEVNULL
    args = [*QEMU, "-icount", icount]
    if link == "tt":
        mine, theirs = socket.socketpair()
        args += ["-serial", "none", "-semihosting-config", "enable=on,target=native", "-kernel", str(image)]
        stdin = stdout = theirs
    else:
        listen = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        listen.bind(path)
        listen.listen(1)
        listen.settimeout(timeout_s)
        chardev = ["-chardev", f"socket,id=c,path={path}"]
        if link == "console":
            args += ["-serial", "none", *chardev, "-semihosting-config", "enable=on,target=native,chardev=c"]
        else:
            args += ["-semihosting-config", "enable=on,target=native", *chardev, "-serial", "chardev:c"]
        args += ["-kernel", str(image), "-append", f"link={link}"]
    proc = subprocess.Popen(args, stdin=stdin, stdout=stdout, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        if link == "tt":
            theirs.close()
            sock = mine
        else:
            sock, _ = listen.accept()
        sock.settimeout(timeout_s)
        buf = bytearray()

        def frame() -> bytes:
            while True:
                k = buf.find(0)
                if k >= 0:
                    f = bytes(buf[:k])
                    del buf[:k + 1]
                    return f
                chunk = sock.recv(65536)
                if not chunk:
                    raise RuntimeError(f"{link}: the emulator closed the link")
                buf.extend(chunk)

        assert frame() == b"H"
        msg = bytes(1 + i % 250 for i in range(152)) + b"\0"
        load0 = os.getloadavg()[0]
        t = []
        for _ in range(n):
            a = time.perf_counter()
            sock.sendall(msg)
            try:
                got = frame()
            except TimeoutError:
                return {"t": sorted(t), "load": (load0, os.getloadavg()[0]), "stalled": len(t)}
            if len(got) != 160:
                raise RuntimeError(f"{link}: a reply of the wrong length")
            t.append(time.perf_counter() - a)
        load1 = os.getloadavg()[0]
        sock.sendall(b"Q\0")
        try:
            proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            pass
        return {"t": sorted(t), "load": (load0, load1), "stalled": None}
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        if listen is not None:
            listen.close()
        d.cleanup()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--image", default=str(ROOT / "build" / "firmware" / "dq_link_echo.elf"))
    ap.add_argument("--trips", type=int, default=300, help="round trips over the semihosting transports")
    ap.add_argument("--uart-trips", type=int, default=50, help="round trips over the USART ones")
    ap.add_argument("--starts", type=int, default=4, help="emulator starts tried per transport when one stalls")
    a = ap.parse_args()
    image = Path(a.image)
    if not image.is_file():
        ap.error(f"the echo image {image} is missing: cmake --build build/firmware --target dq_link_echo")
    print(f"{'transport':10s} {'-icount':18s} {'trips':>6s} {'median':>10s} {'mean':>10s} {'p90':>10s}   load average")
    for link, icount in RUNS:
        n = a.uart_trips if link.startswith("uart") else a.trips
        stalls = []
        for _ in range(a.starts):  # a start that stalls is counted, the next one tried
            r = trips(image, link, icount, n)
            if r["stalled"] is None:
                break
            stalls.append(r["stalled"])
        t = r["t"]
        load = f"{r['load'][0]:.2f} -> {r['load'][1]:.2f}"
        note = f"   stalled in {len(stalls)} start(s), after {stalls} trips" if stalls else ""
        if r["stalled"] is not None:
            print(f"{link:10s} {icount:18s} no start completed{note}   {load}", flush=True)
            continue
        print(f"{link:10s} {icount:18s} {n:6d} {1e3 * t[n // 2]:8.3f} ms {1e3 * sum(t) / n:8.3f} ms "
              f"{1e3 * t[int(0.9 * n)]:8.3f} ms   {load}{note}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
