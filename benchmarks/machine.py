"""What a speed figure was measured on: printed at the top of every benchmark (speed varies 3x
between machines and days; AVX-512 or only AVX2 matters for the native code and the network)."""

import os
import platform

WATCHED = ("avx2", "fma", "avx512f", "avx512_vnni", "amx_tile")


def cpu_summary() -> str:
    model, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model in ("", platform.machine()):
                    model = line.split(":", 1)[1].strip()
                elif line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    break
    except OSError:
        pass
    present = [f for f in WATCHED if f in flags] or ["none of " + "/".join(WATCHED)]
    return f"CPU: {model}, {os.cpu_count()} cores, flags: {' '.join(present)}"
