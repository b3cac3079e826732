"""Errors a person can read: a command's bad input as a short message, without a traceback.

Commands check their configs and arguments first, inside :func:`input_errors`: a bad value ends
the command with ``error: <what, which value, what is accepted>`` and exit status 2, before any
environment or model is built. ``TORCHRL_SRL_TRACEBACK=1`` shows the traceback instead.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

#: Set to 1 to see an input error's traceback.
TRACEBACK_ENV = "TORCHRL_SRL_TRACEBACK"
#: What a bad config value, argument or input file raises.
INPUT_ERRORS = (ValueError, KeyError, OSError)


@contextlib.contextmanager
def input_errors() -> Iterator[None]:
    """Turn an :data:`INPUT_ERRORS` raised in the block into a short message and exit 2."""
    try:
        yield
    except INPUT_ERRORS as error:
        if os.environ.get(TRACEBACK_ENV) == "1":
            raise
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        lines = str(message).strip().splitlines() or [type(error).__name__]
        print(f"error: {lines[0]}", *lines[1:2], sep="\n", file=sys.stderr)
        print(f"({TRACEBACK_ENV}=1 shows the traceback)", file=sys.stderr)
        raise SystemExit(2) from None


def refuse_undeclared_keys(config_name: str, overrides: list[str]) -> None:
    """``ValueError`` for a ``+key=value`` (or ``++``) override whose key config ``config_name``
    does not declare: nothing reads such a key, so it would be ignored without a word.

    Call inside a Hydra app (it composes the config without those overrides to compare).
    """
    from hydra import compose
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    parsed = OverridesParser.create().parse_overrides(overrides)
    groups = GlobalHydra.instance().config_loader()
    adds = [
        o
        for o in parsed
        if (o.is_add() or o.is_force_add())
        and not o.key_or_group.startswith("hydra")
        # +<group>=<option> adds a config (e.g. +coefs=torcs_track_car): declared by its file
        and not groups.get_group_options(o.key_or_group)
    ]
    if not adds:
        return
    declared = compose(
        config_name=config_name, overrides=[o.input_line for o in parsed if o not in adds]
    )
    for override in adds:
        if OmegaConf.select(declared, override.key_or_group, default=_UNDECLARED) is _UNDECLARED:
            raise ValueError(
                f"{override.input_line}: the {config_name} config declares no "
                f"{override.key_or_group!r}, so nothing would read it"
            )


_UNDECLARED = object()


#: Command-line keys that name a directory (a run's, or a grid's results root).
DIRECTORY_KEYS = ("run_dir", "resume", "results_root")


def refuse_files_as_directories(arguments: list[str]) -> None:
    """``ValueError`` for a ``run_dir=``, ``resume=`` or ``results_root=`` argument that names
    an existing file: Hydra would make its output directory there before any check of ours."""
    for argument in arguments:
        key, _, value = argument.partition("=")
        value = value.strip("'\"")
        if key.lstrip("+") in DIRECTORY_KEYS and value and Path(value).is_file():
            raise ValueError(f"{key}={value!r} is a file: expected a directory (or one to create)")


#: Command-line keys that once chose the simulator; ``tracks=<name>`` does now, everywhere.
SIMULATOR_KEYS = ("env.backend", "track_set")


def refuse_other_simulator_spellings(arguments: list[str]) -> None:
    """``ValueError`` for an ``env.backend=`` or ``track_set=`` argument: the simulator (its
    backend and track pool) is the ``tracks`` config group's choice, in recipes and
    ``reproduce.py`` alike (``recipes/config/tracks/<name>.yaml``)."""
    for argument in arguments:
        key, equals, value = argument.partition("=")
        if equals and key.lstrip("+~") in SIMULATOR_KEYS:
            name = value.strip("'\"") or "torcs"
            raise ValueError(
                f"{argument}: the simulator is picked with tracks=<name> "
                f"(recipes/config/tracks/<name>.yaml), e.g. tracks={name}"
            )


def run_main(main: Callable[[], None]) -> None:
    """A command's Hydra ``main``, after the checks Hydra's start-up would come before."""
    with input_errors():
        refuse_files_as_directories(sys.argv[1:])
        refuse_other_simulator_spellings(sys.argv[1:])
    main()
