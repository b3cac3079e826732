"""One console-mode ``torcs-bin`` process running the bridge robot, and its private directories.

``torcs-bin`` is started directly (the ``/usr/games/torcs`` wrapper hides crashes and always exits
0), in its own session and process group, with a private local directory and race file in a
temporary folder. Only the process group of a process started here is ever signalled, and only
while that process is still our un-reaped child (so its pid cannot have been reused).
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from torchrl_srl.envs.torcs.paths import BRIDGE_NAME, TorcsInstall

log = logging.getLogger(__name__)

RACE_NAME = "Practice"
#: A practice session never ends by itself before this many laps; episodes are ended by the
#: client (END) long before.
PRACTICE_LAPS = 1000


def track_category(install: TorcsInstall, track: str) -> str:
    """The category folder (road, oval, dirt) holding ``track``; ValueError naming the choices."""
    tracks_dir = install.data_dir / "tracks"
    for category_dir in sorted(tracks_dir.iterdir()):
        if (category_dir / track / f"{track}.xml").is_file():
            return category_dir.name
    available = sorted(p.name for p in tracks_dir.glob("*/*") if p.is_dir())
    raise ValueError(f"unknown TORCS track {track!r}; installed tracks: {', '.join(available)}")


def race_xml(track: str, category: str, races: int) -> str:
    """A console race file: ``races`` practice sessions in a row on one track, one bridge car."""
    races_section = "\n".join(
        f'    <section name="{i}"><attstr name="name" val="{RACE_NAME}"/></section>'
        for i in range(1, races + 1)
    )
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<params name="srl_race" type="param" mode="mw">
  <section name="Header">
    <attstr name="name" val="srl_race"/>
    <attstr name="description" val="torchrl-srl TorcsEnv"/>
    <attnum name="priority" val="10"/>
  </section>
  <section name="Tracks">
    <attnum name="maximum number" val="1"/>
    <section name="1">
      <attstr name="name" val={quoteattr(track)}/>
      <attstr name="category" val={quoteattr(category)}/>
    </section>
  </section>
  <section name="Races">
{races_section}
  </section>
  <section name="{RACE_NAME}">
    <attnum name="laps" val="{PRACTICE_LAPS}"/>
    <attstr name="type" val="practice"/>
    <attstr name="starting order" val="drivers list"/>
    <attstr name="restart" val="no"/>
    <attstr name="display mode" val="results only"/>
    <attstr name="display results" val="no"/>
  </section>
  <section name="Drivers">
    <attnum name="maximum number" val="1"/>
    <section name="1">
      <attnum name="idx" val="0"/>
      <attstr name="module" val="{BRIDGE_NAME}"/>
    </section>
  </section>
</params>
"""


class TorcsProcess:
    """A temporary folder (local directory, race file, log) and at most one ``torcs-bin`` in it."""

    def __init__(
        self,
        install: TorcsInstall,
        track: str,
        races_per_process: int,
        cpus: frozenset[int] | None = None,
    ) -> None:
        self.install = install
        self.cpus = cpus
        race = race_xml(track, track_category(install, track), races_per_process)  # checks track
        self.workdir = Path(tempfile.mkdtemp(prefix="torchrl-srl-torcs-"))
        self.local_dir = self.workdir / "local"
        shutil.copytree(install.config_dir, self.local_dir, symlinks=True)
        self.race_file = self.workdir / "race.xml"
        self.race_file.write_text(race)
        self.log_path = self.workdir / "torcs.log"
        self.proc: subprocess.Popen | None = None
        self.launches = 0

    def launch(self, bridge_env: dict[str, str]) -> None:
        """Start a fresh ``torcs-bin`` (the previous one, if any, is stopped first)."""
        self.stop()
        # Results of finished races pile up in the local directory; they are not needed.
        shutil.rmtree(self.local_dir / "results", ignore_errors=True)
        env = {
            **os.environ,
            **bridge_env,
            "LD_LIBRARY_PATH": str(self.install.system_lib_dir / "lib"),
        }
        cmd = [
            str(self.install.torcs_bin),
            "-l",
            str(self.local_dir),
            "-L",
            str(self.install.lib_dir),
            "-D",
            str(self.install.data_dir),
            "-r",
            str(self.race_file),
        ]
        with open(self.log_path, "ab") as log_file:
            self.proc = subprocess.Popen(
                cmd,
                cwd=self.install.data_dir,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=log_file,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        if self.cpus is not None:
            with contextlib.suppress(ProcessLookupError):  # it may already have failed
                os.sched_setaffinity(self.proc.pid, self.cpus)
        self.launches += 1

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def exit_status(self) -> int | None:
        return self.proc.poll() if self.proc is not None else None

    def log_tail(self, lines: int = 12) -> str:
        try:
            text = self.log_path.read_text(errors="replace")
        except FileNotFoundError:
            return ""
        return "\n".join(text.splitlines()[-lines:])

    def stop(self) -> None:
        """SIGKILL our process group (a stopped process dies too) and reap the process."""
        proc, self.proc = self.proc, None
        if proc is None:
            return
        if proc.poll() is None:  # still our un-reaped child: its pid (= pgid) is ours
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            log.error("torcs-bin pid %d did not die after SIGKILL", proc.pid)

    def close(self) -> None:
        self.stop()
        shutil.rmtree(self.workdir, ignore_errors=True)
