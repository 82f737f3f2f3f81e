"""The ``rangefuse`` command installed with the package: the command line's own entry
point (the same Rust code as the ``rangefuse`` binary), run in this process."""

import sys


def main() -> None:
    from rangefuse._rangefuse import _run_cli

    sys.exit(_run_cli(["rangefuse", *sys.argv[1:]]))


if __name__ == "__main__":
    main()
