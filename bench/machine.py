"""One line that says which machine and library versions a benchmark ran on."""

import os
import platform


def machine_line() -> str:
    import numpy
    import scipy
    import shapely

    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    memory = "?"
    try:
        with open("/proc/meminfo") as handle:
            kib = int(handle.readline().split()[1])
            memory = f"{kib / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    distro = ""
    try:
        with open("/etc/os-release") as handle:
            fields = dict(line.rstrip().split("=", 1) for line in handle if "=" in line)
            distro = fields.get("PRETTY_NAME", "").strip('"')
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, {memory}; {distro}; Python {platform.python_version()}, "
            f"numpy {numpy.__version__}, scipy {scipy.__version__}, shapely {shapely.__version__} "
            f"(GEOS {'.'.join(map(str, shapely.geos_version))})")
