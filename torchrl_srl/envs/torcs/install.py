"""Install the real TORCS backend: ``python -m torchrl_srl.envs.torcs.install [--prefix DIR]``.

Idempotent; each step is skipped when its result is already there:

1. Debian packages: ``torcs`` (the simulator), ``g++``, ``libplib-dev`` (``plib/sg.h``, included by
   TORCS's ``car.h``) and ``xz-utils``; for camera images (``TorcsEnv(pixels=True)``, GUI TORCS on
   a virtual display) also ``xvfb``, ``xdotool`` (the key presses that start a race from the
   menus), ``libgl1-mesa-dri`` (software OpenGL) and ``libgl-dev`` (``GL/gl.h`` for the bridge);
   through apt-get (as root, or through sudo).
2. The TORCS 1.3.7 headers. Debian ships no torcs-dev package, so they come from Debian's own
   source package (fetched with a private deb-src list, nothing changed in /etc/apt); only the
   header folders are extracted and cached under the prefix, the source tarball is then deleted.
3. The bridge robot, compiled with g++ against those headers (rebuilt when its sources change).
4. A private LIBDIR (our driver plus links to the system's TORCS modules) and a config template
   made by TORCS's own ``setup_linux.sh``, both under the prefix.

Nothing is written into the system's TORCS folders. ``install.json`` is written last.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from torchrl_srl.envs.torcs.paths import (
    BRIDGE_NAME,
    BRIDGE_SOURCE_DIR,
    MANIFEST_NAME,
    TorcsInstall,
    bridge_source_hash,
    default_prefix,
)

PACKAGES = ("torcs", "g++", "libplib-dev", "xz-utils")
#: What GUI TORCS with camera images needs on top (see TorcsEnv's ``pixels``).
PIXEL_PACKAGES = ("xvfb", "xdotool", "libgl1-mesa-dri", "libgl-dev")
TORCS_UPSTREAM_VERSION = "1.3.7"
#: Header folders of the TORCS source tree the bridge includes.
HEADER_DIRS = (
    "src/interfaces",
    "src/libs/tgf",
    "src/libs/robottools",
    "src/libs/math",
    "src/linux",
)
DATA_DIR = Path("/usr/share/games/torcs")
CAR = "car1-trb1"


class InstallError(RuntimeError):
    """One step cannot be done; the message says which and why."""


def _run(cmd: list[str], what: str, **kwargs) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(cmd, check=True, capture_output=True, text=True, **kwargs)
    except FileNotFoundError as err:
        raise InstallError(f"{what}: {cmd[0]} not found") from err
    except subprocess.CalledProcessError as err:
        tail = (err.stderr or err.stdout or "").strip().splitlines()[-15:]
        message = f"{what} failed ({' '.join(cmd[:3])} ...):\n  " + "\n  ".join(tail)
        raise InstallError(message) from None


def _log(message: str) -> None:
    print(f"torcs install: {message}", flush=True)


def _as_root(cmd: list[str]) -> list[str]:
    if os.geteuid() == 0:
        return cmd
    if shutil.which("sudo"):
        return ["sudo", "-n", *cmd]
    raise InstallError(
        f"installing Debian packages needs root: run `{' '.join(cmd)}` as root, or this installer"
        " as root / with sudo"
    )


def installed_packages(packages: tuple[str, ...]) -> set[str]:
    out = subprocess.run(
        ["dpkg-query", "-W", "-f=${Package} ${Status}\n", *packages],
        capture_output=True,
        text=True,
    ).stdout
    return {line.split()[0] for line in out.splitlines() if line.endswith(" installed")}


def ensure_packages() -> None:
    if not shutil.which("apt-get") or not shutil.which("dpkg-query"):
        raise InstallError(
            "no apt-get/dpkg: the TORCS backend needs a Debian-based system (Debian's torcs 1.3.7)"
        )
    wanted = PACKAGES + PIXEL_PACKAGES
    missing = [p for p in wanted if p not in installed_packages(wanted)]
    if not missing:
        _log(f"packages present: {', '.join(wanted)}")
        return
    _log(f"installing {', '.join(missing)} with apt-get")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    _run(_as_root(["apt-get", "update", "-qq"]), "apt-get update", env=env)
    _run(_as_root(["apt-get", "install", "-y", "-qq", *missing]), "apt-get install", env=env)


def _torcs_file(name: str) -> Path:
    listing = _run(["dpkg", "-L", "torcs"], "listing the torcs package").stdout.splitlines()
    for line in listing:
        if line.endswith("/" + name):
            return Path(line)
    raise InstallError(
        f"the torcs package has no {name}: is this Debian's torcs {TORCS_UPSTREAM_VERSION}?"
    )


def _is_distribution(entry: str) -> bool:
    """A Debian or Ubuntu archive (third-party repositories publish no torcs sources)."""
    return bool(re.search(r"^(URIs:|deb ).*\b(debian|ubuntu)\b", entry, re.M | re.I))


def _deb_src_lists() -> str:
    """The system's apt sources turned into deb-src entries (deb822 and one-line formats)."""
    entries: list[str] = []
    for path in sorted(Path("/etc/apt/sources.list.d").glob("*.sources")):
        for stanza in path.read_text().split("\n\n"):
            if re.search(r"^Types:.*\bdeb\b", stanza, re.M) and _is_distribution(stanza):
                entries.append(re.sub(r"^Types:.*$", "Types: deb-src", stanza, flags=re.M))
    one_line = [Path("/etc/apt/sources.list"), *Path("/etc/apt/sources.list.d").glob("*.list")]
    for path in one_line:
        if path.is_file():
            for line in path.read_text().splitlines():
                if line.startswith("deb ") and _is_distribution(line):
                    entries.append("Types: deb-src\n" + _one_line_to_deb822(line[4:]))
    if not entries:
        raise InstallError("no Debian apt source found in /etc/apt to derive a deb-src entry from")
    return "\n\n".join(e.strip() for e in entries) + "\n"


def _one_line_to_deb822(rest: str) -> str:
    options = ""
    if rest.startswith("["):
        options, rest = rest[1:].split("]", 1)
    uri, suite, *components = rest.split()
    lines = [f"URIs: {uri}", f"Suites: {suite}", f"Components: {' '.join(components)}"]
    for option in options.split():
        key, _, value = option.partition("=")
        if key == "signed-by":
            lines.append(f"Signed-By: {value}")
    return "\n".join(lines)


def ensure_headers(prefix: Path) -> Path:
    """The extracted header tree (``<prefix>/headers``), fetched from Debian's source package once."""
    headers = prefix / "headers"
    stamp = headers / ".complete"
    if stamp.is_file():
        _log(f"headers cached in {headers}")
        return headers
    apt_dir = prefix / "apt"
    (apt_dir / "lists" / "partial").mkdir(parents=True, exist_ok=True)
    sources = apt_dir / "deb-src.sources"
    sources.write_text(_deb_src_lists())
    apt_opts = [
        "-o",
        f"Dir::Etc::SourceList={sources}",
        "-o",
        "Dir::Etc::SourceParts=/dev/null",
        "-o",
        f"Dir::State::Lists={apt_dir / 'lists'}",
        "-o",
        f"Dir::Cache={apt_dir / 'cache'}",
    ]
    if os.geteuid() == 0:  # apt's _apt user could not write into the private folders
        apt_opts += ["-o", "APT::Sandbox::User=root"]
    _log("fetching the index of Debian source packages (private list, /etc/apt untouched)")
    _run(["apt-get", *apt_opts, "update", "-qq"], "apt-get update of the deb-src list")
    download = apt_dir / "source"
    download.mkdir(exist_ok=True)
    _log("downloading Debian's torcs source package (~400 MB, once)")
    _run(
        ["apt-get", *apt_opts, "source", "--download-only", "torcs"],
        "downloading the torcs source package (apt-get source)",
        cwd=download,
    )
    tarballs = sorted(download.glob("torcs_*.orig.tar.*"))
    if not tarballs:
        raise InstallError(f"apt-get source left no torcs_*.orig.tar.* in {download}")
    tarball = tarballs[-1]
    if f"_{TORCS_UPSTREAM_VERSION}" not in tarball.name:
        raise InstallError(
            f"the source package is {tarball.name}, but the bridge is written for TORCS "
            f"{TORCS_UPSTREAM_VERSION} (struct layouts differ between versions)"
        )
    _log(f"extracting the headers from {tarball.name}")
    tmp = Path(tempfile.mkdtemp(prefix="headers.", dir=prefix))
    _run(
        [
            "tar",
            "-xf",
            str(tarball),
            "-C",
            str(tmp),
            "--strip-components=1",
            "--wildcards",
            *(f"*/{d}/*.h" for d in HEADER_DIRS),
        ],
        "extracting the TORCS headers",
    )
    # track.h includes <tmath/linalg_t.h>; the source tree keeps that file in src/libs/math.
    (tmp / "include").mkdir()
    (tmp / "include" / "tmath").symlink_to("../src/libs/math")
    stamp_tmp = tmp / ".complete"
    stamp_tmp.write_text(tarball.name + "\n")
    if headers.exists():
        shutil.rmtree(headers)
    tmp.rename(headers)
    shutil.rmtree(apt_dir)  # the headers are the cache; the 400 MB tarball is not needed again
    return headers


def compile_command(headers: Path, system_lib_dir: Path, output: Path) -> list[str]:
    src = headers / "src"
    includes = [
        src / "interfaces",
        src / "libs" / "tgf",
        src / "libs" / "robottools",
        src / "linux",
        headers / "include",
    ]
    return [
        "g++",
        "-O2",
        "-fPIC",
        "-shared",
        "-Wall",
        "-Wextra",
        "-Werror",
        *(arg for inc in includes for arg in ("-isystem", str(inc))),
        "-o",
        str(output),
        str(BRIDGE_SOURCE_DIR / f"{BRIDGE_NAME}.cpp"),
        f"-L{system_lib_dir / 'lib'}",
        "-lrobottools",
        "-ltgf",
    ]


def ensure_bridge(headers: Path, system_lib_dir: Path, lib_dir: Path) -> str:
    """Compile the bridge into ``lib_dir/drivers/srl_bridge/``; returns the source hash built."""
    source_hash = bridge_source_hash()
    driver_dir = lib_dir / "drivers" / BRIDGE_NAME
    so = driver_dir / f"{BRIDGE_NAME}.so"
    stamp = driver_dir / "source-hash"
    if so.is_file() and stamp.is_file() and stamp.read_text().strip() == source_hash:
        _log(f"bridge robot up to date: {so}")
        return source_hash
    driver_dir.mkdir(parents=True, exist_ok=True)
    _log(f"compiling the bridge robot into {so}")
    tmp = so.with_suffix(".so.tmp")
    _run(compile_command(headers, system_lib_dir, tmp), "compiling the bridge robot (g++)")
    tmp.replace(so)  # atomic: a running TORCS keeps the old inode
    stamp.write_text(source_hash + "\n")
    return source_hash


def ensure_lib_dir(system_lib_dir: Path, lib_dir: Path) -> None:
    """LIBDIR for ``torcs-bin -L``: links to the system's modules/lib next to our driver."""
    lib_dir.mkdir(parents=True, exist_ok=True)
    for name in ("modules", "lib"):
        link, target = lib_dir / name, system_lib_dir / name
        if not target.is_dir():
            raise InstallError(f"{target} is missing: the torcs package looks incomplete")
        if link.is_symlink() and link.resolve() == target.resolve():
            continue
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(target)


ROBOT_XML = """<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE params SYSTEM "../../../../config/params.dtd">
<!-- Written by torchrl_srl.envs.torcs.install: the bridge robot's driver description. -->
<params name="{name}" type="robotdef">
  <section name="Robots">
    <section name="index">
      <section name="0">
        <attstr name="name" val="{name}"/>
        <attstr name="desc" val="torchrl-srl lockstep bridge"/>
        <attstr name="team" val="torchrl-srl"/>
        <attstr name="author" val="torchrl-srl"/>
        <attstr name="car name" val="{car}"/>
        <attnum name="race number" val="1"/>
        <attnum name="red" val="1.0"/>
        <attnum name="green" val="0.5"/>
        <attnum name="blue" val="0.0"/>
      </section>
    </section>
  </section>
</params>
"""


def ensure_config(setup_script: Path, config_dir: Path) -> None:
    """The local-directory template: TORCS's own setup script, plus our driver's XML."""
    if not (DATA_DIR / "cars" / CAR).is_dir():
        raise InstallError(f"{DATA_DIR / 'cars' / CAR} is missing: is torcs-data installed?")
    config_dir.mkdir(parents=True, exist_ok=True)
    if not (config_dir / "config" / "raceengine.xml").is_file():
        _log(f"preparing the config template {config_dir} (TORCS's setup_linux.sh)")
        _run(["bash", str(setup_script), str(config_dir)], "setup_linux.sh", cwd=DATA_DIR)
    xml = config_dir / "drivers" / BRIDGE_NAME / f"{BRIDGE_NAME}.xml"
    xml.parent.mkdir(parents=True, exist_ok=True)
    text = ROBOT_XML.format(name=BRIDGE_NAME, car=CAR)
    if not xml.is_file() or xml.read_text() != text:
        xml.write_text(text)


def install(prefix: Path) -> TorcsInstall:
    prefix = prefix.expanduser().resolve()
    prefix.mkdir(parents=True, exist_ok=True)
    ensure_packages()
    torcs_bin = _torcs_file("torcs-bin")
    system_lib_dir = torcs_bin.parent
    setup_script = _torcs_file("setup_linux.sh")
    headers = ensure_headers(prefix)
    lib_dir = prefix / "lib"
    ensure_lib_dir(system_lib_dir, lib_dir)
    source_hash = ensure_bridge(headers, system_lib_dir, lib_dir)
    config_dir = prefix / "config"
    ensure_config(setup_script, config_dir)
    result = TorcsInstall(
        torcs_bin=torcs_bin,
        data_dir=DATA_DIR,
        system_lib_dir=system_lib_dir,
        lib_dir=lib_dir,
        config_dir=config_dir,
        bridge_hash=source_hash,
    )
    manifest = prefix / MANIFEST_NAME
    tmp = manifest.with_suffix(".tmp")
    tmp.write_text(result.to_json() + "\n")
    tmp.replace(manifest)
    _log(f"done: {manifest}")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m torchrl_srl.envs.torcs.install", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--prefix",
        type=Path,
        default=default_prefix(),
        help="where to put headers, the robot and configs (default: $TORCHRL_SRL_TORCS_HOME or "
        "~/.cache/torchrl-srl/torcs)",
    )
    args = parser.parse_args(argv)
    try:
        install(args.prefix)
    except InstallError as err:
        print(f"torcs install: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
