"""Atomic figure files for the plotting tools, the discipline of the C++ side
(host_sim/src/host/files.cpp, write_file_atomic): the figure goes to "<path>.tmp-<pid>" in the
same directory, is flushed to the disk (fsync), renamed over <path> and the directory entry
flushed, so a reader (report.md's links, a resumed run) sees the old figure or the whole new
one, never a torn PNG; on any error the temporary is removed and the error propagates (a full
disk ends the script with a non-zero status, named in the caller's message)."""
import os

import matplotlib.pyplot as plt


def save_png_atomic(fig, path, dpi):
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format="png")
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        plt.close(fig)
    fd = os.open(os.path.dirname(os.path.abspath(path)), os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
