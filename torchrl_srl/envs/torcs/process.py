"""One ``torcs-bin`` process running the bridge robot, and its private directories.

Console mode (``-r race.xml``) needs no display. With camera images (``pixels``) TORCS runs its GUI
on a virtual X display of its own (one ``Xvfb`` per instance, display number chosen by Xvfb itself
through ``-displayfd``, so instances never race for a number): the race file becomes the local
directory's Quick Race, the window is the image size, the HUD and sound are switched off in the
local config, and :meth:`TorcsProcess.press_start` presses Return (xdotool) to walk the menus
(splash, main menu, Race, Quick Race, New Race; for the event's next race, the results screen of
the one before) until the bridge reports the first observation.

``torcs-bin`` is started directly (the ``/usr/games/torcs`` wrapper hides crashes and always exits
0), in its own session and process group, with a private local directory and race file in a
temporary folder named after the owning pid (a later launch removes those of dead owners). Only
the process group of a process started here is ever signalled, and only while that process is
still our un-reaped child (so its pid cannot have been reused). The virtual display admits only
clients holding the cookie in that folder's Xauthority file.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import re
import secrets
import select
import shutil
import signal
import struct
import subprocess
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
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


class DisplayError(RuntimeError):
    """GUI TORCS cannot be given a virtual display; the message names what is missing."""


def race_xml(track: str, category: str, races: int, gui: bool = False) -> str:
    """A race file: ``races`` practice sessions in a row on one track, one bridge car; with
    ``gui`` the 3D view is drawn (display mode normal) and follows the bridge's car."""
    display_mode = "normal" if gui else "results only"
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
    <attstr name="display mode" val="{display_mode}"/>
    <attstr name="display results" val="no"/>
  </section>
  <section name="Drivers">
    <attnum name="maximum number" val="1"/>
    <attstr name="focused module" val="{BRIDGE_NAME}"/>
    <attnum name="focused idx" val="0"/>
    <section name="1">
      <attnum name="idx" val="0"/>
      <attstr name="module" val="{BRIDGE_NAME}"/>
    </section>
  </section>
</params>
"""


_DISPLAY_SETTINGS = """
      <attnum name="camera head list" val="0"/>
      <attnum name="camera" val="2"/>
      <attnum name="enable mirror" val="0"/>
      <attnum name="driver board" val="0"/>
      <attnum name="driver counter" val="0"/>
      <attnum name="leader board" val="0"/>
      <attnum name="debug info" val="0"/>
      <attnum name="G graph" val="0"/>
      <attnum name="arcade" val="0"/>
      <attnum name="map mode" val="0"/>"""
#: Screen 0's 3D view and the bridge car's own settings (which TORCS reads last): the camera
#: inside the car at the driver's position (list 0, camera 2; camera 0 of that list is a chase
#: view), no mirror, no HUD (driver board, counter, leader board, debug info with the FPS
#: counter, G graph, arcade board, track map).
GRAPH_DISPLAY_MODE = f"""  <section name="Display Mode">
    <section name="0">{_DISPLAY_SETTINGS}
    </section>
    <section name="{BRIDGE_NAME}">{_DISPLAY_SETTINGS}
    </section>
  </section>
</params>"""


#: TorcsEnv's default for graph.xml's "fov factor" (Debian's default 2.0): it scales the driver camera's far plane
#: (600 m x factor) and its fog (300-600 m x factor), and with them how much of the track TORCS
#: culls, transforms and draws per frame, the bulk of a frame's cost with software OpenGL. At 0.5
#: the view ends at 300 m, where a 10 m wide road is 2 pixels of the 64-pixel frame, so the
#: frames differ from 2.0's only in faint distant scenery (README, "TORCS camera").
VIEW_DISTANCE_FACTOR = 0.5


def configure_gui(
    local_dir: Path, pixels: int, view_distance_factor: float = VIEW_DISTANCE_FACTOR
) -> None:
    """Edit a local directory's TORCS config for headless camera images of ``pixels`` square, the
    view reaching ``view_distance_factor`` x 600 m."""
    config = local_dir / "config"
    screen = config / "screen.xml"
    text = screen.read_text()
    text = re.sub(r'(<attnum name="x" val=")\d+', rf"\g<1>{pixels}", text)
    text = re.sub(r'(<attnum name="y" val=")\d+', rf"\g<1>{pixels}", text)
    screen.write_text(text)
    graph = config / "graph.xml"
    text = re.sub(r'\s*<section name="Display Mode">.*</params>', "", graph.read_text(), flags=re.S)
    text, found = re.subn(
        r'(<attnum name="fov factor" val=")[^"]*', rf"\g<1>{view_distance_factor}", text
    )
    if found != 1:
        raise RuntimeError(f"{graph} has no Graphic/fov factor to set (not TORCS 1.3.7's file?)")
    graph.write_text(text.replace("</params>", "") + "\n" + GRAPH_DISPLAY_MODE + "\n")
    sound = config / "sound.xml"
    sound.write_text(
        re.sub(r'(<attstr name="state" val=")\w+', r"\g<1>disabled", sound.read_text())
    )


def _need_program(name: str, package: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise DisplayError(
            f"TorcsEnv(pixels=True) needs {name} (Debian package {package}), which is not on PATH:"
            " run `python -m torchrl_srl.envs.torcs.install`"
        )
    return path


_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL when the process that started it dies, so that a crashed
    or killed Python leaves no Xvfb or TORCS behind (the bridge's watchdog would stop an abandoned
    TORCS only after minutes, and never one still in its GUI menus)."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


_launchers: dict[int, ThreadPoolExecutor] = {}
_launchers_lock = threading.Lock()


def _spawn(cmd: list[str], **kwargs) -> subprocess.Popen:
    """``subprocess.Popen(cmd, preexec_fn=_die_with_parent, **kwargs)`` from this process's
    launcher thread.

    The parent-death signal fires when the *thread* that forked the child ends, not the process:
    a reset in a short-lived thread would kill its TORCS as that thread exits. The launcher
    thread lives as long as the process (one per pid: a forked child makes its own).
    """
    with _launchers_lock:
        launcher = _launchers.get(os.getpid())
        if launcher is None:
            launcher = ThreadPoolExecutor(1, thread_name_prefix="torcs-launcher")
            _launchers[os.getpid()] = launcher
    return launcher.submit(subprocess.Popen, cmd, preexec_fn=_die_with_parent, **kwargs).result()


#: Temporary folders are named ``<prefix><owner pid>-<random>``.
WORKDIR_PREFIX = "torchrl-srl-torcs-"


def remove_stale_workdirs(root: Path | None = None) -> list[Path]:
    """Remove this user's temporary folders whose owner process is gone (SIGKILLed: nothing else
    could remove them); returns those removed."""
    root = Path(root if root is not None else tempfile.gettempdir())
    removed = []
    for path in root.glob(f"{WORKDIR_PREFIX}*"):
        owner = re.fullmatch(rf"{WORKDIR_PREFIX}(\d+)-\w+", path.name)
        if owner is None or path.stat().st_uid != os.getuid() or _alive(int(owner[1])):
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def write_xauthority(path: Path) -> None:
    """An Xauthority file with one MIT-MAGIC-COOKIE-1 of 16 random bytes for any display (family
    FamilyWild, no display number: Xvfb picks its number only when it starts)."""

    def field(data: bytes) -> bytes:
        return struct.pack(">H", len(data)) + data

    entry = struct.pack(">H", 0xFFFF) + field(b"") + field(b"")
    entry += field(b"MIT-MAGIC-COOKIE-1") + field(secrets.token_bytes(16))
    path.touch(mode=0o600)
    path.write_bytes(entry)


class VirtualDisplay:
    """One ``Xvfb`` in its own process group, on a display number it picked itself; it dies with
    the process that started it."""

    def __init__(
        self, side: int, log_path: Path, auth_path: Path, start_timeout_s: float = 10.0
    ) -> None:
        xvfb = _need_program("Xvfb", "xvfb")
        read_fd, write_fd = os.pipe()
        with open(log_path, "ab") as log_file:
            self.proc = _spawn(
                [
                    xvfb,
                    "-displayfd",
                    str(write_fd),
                    "-auth",
                    str(auth_path),
                    "-screen",
                    "0",
                    f"{side}x{side}x24",
                    "-nolisten",
                    "tcp",
                    "+extension",
                    "GLX",
                ],
                pass_fds=(write_fd,),
                stdin=subprocess.DEVNULL,
                stdout=log_file,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        os.close(write_fd)
        number = b""
        deadline = time.monotonic() + start_timeout_s
        try:
            while not number.endswith(b"\n"):
                left = deadline - time.monotonic()
                ready = select.select([read_fd], [], [], max(left, 0))[0] if left > 0 else []
                chunk = os.read(read_fd, 16) if ready else b""
                if not chunk:  # timed out, or Xvfb exited (pipe closed)
                    self.close()
                    raise DisplayError(
                        f"Xvfb did not start a display within {start_timeout_s} s (exit status "
                        f"{self.proc.returncode}); its log: {log_path}"
                    )
                number += chunk
        finally:
            os.close(read_fd)
        self.name = f":{int(number)}"

    def close(self) -> None:
        proc = self.proc
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=10)


class TorcsProcess:
    """A temporary folder (local directory, race file, log) and at most one ``torcs-bin`` in it;
    with ``pixels`` also the virtual display GUI TORCS runs on."""

    #: Seconds between the Return presses that walk the menus to the race.
    PRESS_INTERVAL_S = 0.1

    def __init__(
        self,
        install: TorcsInstall,
        track: str,
        races_per_process: int,
        cpus: frozenset[int] | None = None,
        pixels: int = 0,
        view_distance_factor: float = VIEW_DISTANCE_FACTOR,
    ) -> None:
        self.install = install
        self.cpus = cpus
        self.pixels = pixels
        gui = pixels > 0
        race = race_xml(track, track_category(install, track), races_per_process, gui)
        if gui:  # fail here, not at the first reset
            _need_program("Xvfb", "xvfb")
        self.xdotool = _need_program("xdotool", "xdotool") if gui else None
        remove_stale_workdirs()
        self.workdir = Path(tempfile.mkdtemp(prefix=f"{WORKDIR_PREFIX}{os.getpid()}-"))
        self.local_dir = self.workdir / "local"
        self.xauthority = self.workdir / "Xauthority"
        try:
            shutil.copytree(install.config_dir, self.local_dir, symlinks=True)
            if gui:  # the GUI's Quick Race menu runs this file
                write_xauthority(self.xauthority)
                self.race_file = self.local_dir / "config" / "raceman" / "quickrace.xml"
                configure_gui(self.local_dir, pixels, view_distance_factor)
            else:
                self.race_file = self.workdir / "race.xml"
            self.race_file.write_text(race)
        except BaseException:
            shutil.rmtree(self.workdir, ignore_errors=True)  # nobody else can remove it
            raise
        self.log_path = self.workdir / "torcs.log"
        self.display: VirtualDisplay | None = None
        self.proc: subprocess.Popen | None = None
        self.launches = 0
        self.last_press = 0.0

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
        ]
        if self.pixels:
            if self.display is None or self.display.proc.poll() is not None:
                self.display = VirtualDisplay(
                    self.pixels, self.workdir / "xvfb.log", self.xauthority
                )
            env.update(self.display_env())
            self.last_press = time.monotonic()  # give the window time to appear
        else:
            cmd += ["-r", str(self.race_file)]
        with open(self.log_path, "ab") as log_file:
            self.proc = _spawn(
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

    def press_start(self) -> None:
        """GUI mode, while waiting for the race: press Return every PRESS_INTERVAL_S (each press
        takes the menus one screen further; the race screen ignores it)."""
        now = time.monotonic()
        if not self.pixels or now - self.last_press < self.PRESS_INTERVAL_S:
            return
        self.last_press = now
        with contextlib.suppress(subprocess.TimeoutExpired):
            subprocess.run(
                [self.xdotool, "key", "Return"],
                env={**os.environ, **self.display_env()},
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                timeout=2,
            )

    def display_env(self) -> dict[str, str]:
        """The environment a client of the virtual display needs (GUI mode, once launched)."""
        return {"DISPLAY": self.display.name, "XAUTHORITY": str(self.xauthority)}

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
        if self.display is not None:
            self.display.close()
            self.display = None
        shutil.rmtree(self.workdir, ignore_errors=True)
