#!/usr/bin/env python3
"""Guest instructions a program executes under qemu-user, exactly.

    tools/qemu_icount.py QEMU [QEMU options] -- PROGRAM [ARGS...]

qemu logs every translation block it translates (-d in_asm: the block's guest
instructions, once) and every block it executes (-d exec, with nochain so that
chained blocks are logged too). The count is the sum, over executed blocks, of
the instructions of the block translated at that address most recently (qemu
translates before it first executes, and again after a flush). Prints the
total on stdout; the program's own output goes to stderr.
Used by tools/bench.sh for the ARM builds: the difference of two runs (N and 0
steps) is the count of N steps, the start-up cancelling.
"""
import os
import re
import subprocess
import sys
import tempfile

TRACE = re.compile(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/")
INSN = re.compile(r"^0x([0-9a-f]+):\s")


def count(log_path: str) -> int:
    sizes: dict[int, int] = {}
    total = 0
    block_pc = None
    block_n = 0
    with open(log_path, encoding="latin-1") as f:
        for line in f:
            if line.startswith("Trace "):
                if block_pc is not None:
                    sizes[block_pc] = block_n
                    block_pc = None
                m = TRACE.match(line)
                if not m:
                    raise SystemExit(f"qemu_icount: unexpected trace line: {line!r}")
                pc = int(m.group(1), 16)
                if pc not in sizes:
                    raise SystemExit(f"qemu_icount: block {pc:#x} executed before it was translated")
                total += sizes[pc]
            elif line.startswith("IN:"):
                if block_pc is not None:
                    sizes[block_pc] = block_n
                block_pc = None
                block_n = 0
            else:
                m = INSN.match(line)
                if m:
                    if block_pc is None and block_n == 0:
                        block_pc = int(m.group(1), 16)
                    block_n += 1
    return total


def main() -> int:
    if "--" not in sys.argv:
        print(__doc__, file=sys.stderr)
        return 2
    sep = sys.argv.index("--")
    qemu = sys.argv[1:sep]
    prog = sys.argv[sep + 1:]
    if not qemu or not prog:
        print(__doc__, file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as d:
        log = os.path.join(d, "qemu.log")
        r = subprocess.run(qemu + ["-d", "in_asm,exec,nochain", "-D", log] + prog, stdout=sys.stderr)
        if r.returncode != 0:
            print(f"qemu_icount: {' '.join(prog)} exited with {r.returncode}", file=sys.stderr)
            return 1
        print(count(log))
    return 0


if __name__ == "__main__":
    sys.exit(main())
