"""The values of the `macob` command's arguments, checked: a motor command (--motor, --random)
the random seeds and the TLS files of a Dask scheduler; `CommandError` is a user error the CLI
reports in one line."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from macob.extras import MissingExtra


class CommandError(Exception):
    """A user error the CLI reports in one line."""


def parse_motor(args: argparse.Namespace, motor_dim: int) -> np.ndarray:
    """A motor command (motor_dim,) in [-1, 1] from --motor (comma list or .npy file) or --random.

    A command of another shape or with a value outside [-1, 1] is refused (not reshaped or
    clipped): the movement rendered is the one given.
    """
    if (args.motor is None) == (args.random is None):
        raise CommandError("give exactly one of --motor and --random")
    if args.random is not None:
        return np.random.default_rng(args.random).uniform(-1, 1, motor_dim)
    if args.motor.endswith((".npy", ".npz")):
        motor = load_motor_file(Path(args.motor))
    else:
        try:
            motor = np.array([float(v) for v in args.motor.split(",")])
        except ValueError:
            raise CommandError(
                f"--motor must be comma-separated numbers, got {args.motor!r}"
            ) from None
    if motor.shape != (motor_dim,):
        raise CommandError(
            f"--motor must hold {motor_dim} values, shape ({motor_dim},); got shape {motor.shape}"
        )
    if not np.isfinite(motor).all():
        raise CommandError(
            f"--motor holds a non-finite value at index {int(np.argmin(np.isfinite(motor)))}"
        )
    outside = np.flatnonzero(np.abs(motor) > 1)
    if outside.size:
        raise CommandError(
            f"--motor values must be in [-1, 1], got {motor[outside[0]]:g} at "
            f"index {outside[0]} ({outside.size} outside)"
        )
    return motor


def load_motor_file(path: Path) -> np.ndarray:
    """The float array of a .npy file (numpy.save), read without pickles."""
    if path.suffix == ".npz":
        raise CommandError(f"--motor takes a .npy file (numpy.save of one array), got {path}")
    if not path.is_file():
        raise CommandError(f"motor file not found: {path}")
    try:
        motor = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError):
        raise CommandError(
            f"{path} is not a .npy file of numbers (numpy.save); pickled objects are not read"
        ) from None
    if not np.issubdtype(motor.dtype, np.number) or np.iscomplexobj(motor):
        raise CommandError(f"{path} holds {motor.dtype} values, expected real numbers")
    return motor.astype(float)


def check_seeds(args: argparse.Namespace) -> None:
    for option in ("seed", "random"):
        value = getattr(args, option, None)
        if isinstance(value, int) and value < 0:
            raise CommandError(
                f"--{option} is a random seed: it must be a non-negative integer, got {value}"
            )


def security_of(args: argparse.Namespace) -> Any:
    """A distributed Security from --tls-ca-file / --tls-cert / --tls-key, or None (Dask's
    configuration, distributed.comm.tls.*, applies)."""
    files = {
        "--tls-ca-file": args.tls_ca_file,
        "--tls-cert": args.tls_cert,
        "--tls-key": args.tls_key,
    }
    if not any(files.values()):
        return None
    if args.scheduler is None:
        raise CommandError("--tls-ca-file, --tls-cert and --tls-key are for --scheduler")
    if not (args.tls_ca_file and args.tls_cert):
        raise CommandError(
            "a TLS scheduler needs --tls-ca-file and --tls-cert (and --tls-key "
            "unless the key is in the certificate file)"
        )
    for option, file in files.items():
        if file and not Path(file).is_file():
            raise CommandError(f"{option}: file not found: {file}")
    try:
        from distributed.security import Security  # lazy: Dask only for a TLS scheduler
    except ImportError:
        raise MissingExtra("cluster", "--scheduler (a Dask cluster)") from None

    return Security(
        tls_ca_file=args.tls_ca_file,
        tls_client_cert=args.tls_cert,
        tls_client_key=args.tls_key,
        require_encryption=True,
    )
