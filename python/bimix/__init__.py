"""bimix from Python: the same engine, protocol and command line as the Rust binary.

    import bimix
    scene = bimix.Scene(2, alpha=2.0, p=50, box_mm=24, seed=1)
    res = bimix.prepare(scene)            # deposit, compress to 100 kPa, measure
    res.summary["zl"], res.positions.shape, res.contacts["normal_force"]
    res.write("out/p"); sh = bimix.shear("out/p", case=2)   # Table 2's case 2
    sh["summary"]["phi_max_deg"], sh["series"]["ratio"]

Every function here calls the Rust library (the code `bimix prepare/sweep/crosscheck` runs);
long runs release the GIL and stop on Ctrl-C with KeyboardInterrupt. Bad input raises ValueError
naming the field; an unstable run raises UnstableError, a stage that does not converge
NotConvergedError, a missing or failing YADE/LIGGGHTS ExternalCodeError.
"""

from ._bimix import (  # noqa: F401
    ExternalCodeError,
    NotConvergedError,
    Prepared,
    Scene,
    UnstableError,
    __version__,
    cli,
    crosscheck,
    prepare,
    shear,
    sweep,
)

__all__ = [
    "Scene",
    "Prepared",
    "prepare",
    "shear",
    "sweep",
    "crosscheck",
    "cli",
    "UnstableError",
    "NotConvergedError",
    "ExternalCodeError",
    "main",
]


def main() -> None:
    """The `bimix` console script: the Rust command line, run in-process."""
    import signal
    import sys

    # Ctrl-C ends the command as it ends the Rust binary (Python's handler would wait).
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(cli(sys.argv[1:]))
