"""The installer and how TorcsEnv reports a missing installation."""

import re
import subprocess
import sys

import pytest

from torchrl_srl.envs.torcs import TorcsEnv, TorcsNotInstalledError, install
from torchrl_srl.envs.torcs.paths import INSTALL_COMMAND, default_prefix, load_install


def test_missing_installation_names_the_install_command(tmp_path):
    with pytest.raises(TorcsNotInstalledError, match=re.escape(INSTALL_COMMAND)):
        load_install(tmp_path)
    with pytest.raises(TorcsNotInstalledError, match=re.escape(INSTALL_COMMAND)):
        TorcsEnv(install_prefix=tmp_path)


def test_prefix_comes_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("TORCHRL_SRL_TORCS_HOME", str(tmp_path))
    assert default_prefix() == tmp_path


def test_one_line_apt_source_becomes_a_deb_src_entry():
    entry = install._one_line_to_deb822(
        "[arch=amd64 signed-by=/usr/share/keyrings/k.gpg] http://deb.debian.org/debian bookworm main contrib"
    )
    assert entry.splitlines() == [
        "URIs: http://deb.debian.org/debian",
        "Suites: bookworm",
        "Components: main contrib",
        "Signed-By: /usr/share/keyrings/k.gpg",
    ]


def test_no_apt_is_one_clear_error(monkeypatch):
    # A system without apt cannot be produced on this Debian machine: hide the tools instead.
    monkeypatch.setattr(install.shutil, "which", lambda name: None)
    with pytest.raises(install.InstallError, match=r"no apt-get/dpkg: .*Debian"):
        install.ensure_packages()


def test_compile_error_is_one_clear_error(tmp_path):
    # Real g++ against an empty header tree: the robot cannot compile.
    (tmp_path / "headers").mkdir()
    with pytest.raises(install.InstallError, match=r"compiling the bridge robot \(g\+\+\) failed"):
        install.ensure_bridge(tmp_path / "headers", tmp_path / "system", tmp_path / "lib")


@pytest.mark.torcs
def test_installer_rerun_is_idempotent_and_rebuilds_nothing():
    before = load_install()
    so_mtime = before.bridge_so.stat().st_mtime_ns
    out = subprocess.run(
        [sys.executable, "-m", "torchrl_srl.envs.torcs.install"],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout
    assert "bridge robot up to date" in out
    assert "headers cached" in out
    assert load_install() == before
    assert before.bridge_so.stat().st_mtime_ns == so_mtime


@pytest.mark.torcs
def test_installation_writes_nothing_into_the_system_torcs_folders():
    found = load_install()
    assert not (found.system_lib_dir / "drivers" / "srl_bridge").exists()
    assert not (found.data_dir / "drivers" / "srl_bridge").exists()
    assert found.bridge_so.is_relative_to(default_prefix().resolve())


@pytest.mark.parametrize(
    ("entry", "wanted"),
    [
        ("Types: deb\nURIs: http://deb.debian.org/debian\nSuites: bookworm", True),
        ("deb http://archive.ubuntu.com/ubuntu jammy universe", True),
        ("Types: deb\nURIs: https://deb.nodesource.com/node_20.x\nSuites: nodistro", False),
        ("deb https://packages.cloud.google.com/apt cloud-sdk-bookworm main", False),
    ],
)
def test_deb_src_entries_come_only_from_distribution_archives(entry, wanted):
    assert install._is_distribution(entry) is wanted


@pytest.mark.torcs  # a machine with TORCS installed has Debian/Ubuntu apt sources
def test_this_machines_apt_sources_give_deb_src_entries():
    text = install._deb_src_lists()
    assert "Types: deb-src" in text
    assert "Types: deb\n" not in text
