"""Data provisioning: search path, sha256 verification, and the error when nothing works."""

from __future__ import annotations

import pytest

from hoplib.data import DataError, locate, sha256_file

SHA = "35ca1477407ac6d5a5d11194f4f18c2f4b2b8205167937560dc708a287f7abd5"
FILES = {"eros001708.tab": {"url": "http://127.0.0.1:9/eros001708.tab", "sha256": SHA}}


def test_found_on_search_path_and_copied(tmp_path, data_dir, monkeypatch):
    monkeypatch.setenv("HOPLIB_DATA_DIR", f"{tmp_path / 'empty'}:{data_dir}")
    dest = tmp_path / "resources"
    p = locate("eros001708.tab", FILES, dest_dir=dest)
    assert p == dest / "eros001708.tab"
    assert sha256_file(p) == SHA


def test_checksum_mismatch_and_no_download_names_what_to_set(tmp_path, monkeypatch):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "eros001708.tab").write_text("v 0 0 0\n")
    monkeypatch.setenv("HOPLIB_DATA_DIR", str(bad))
    with pytest.raises(DataError) as ei:
        locate("eros001708.tab", FILES, dest_dir=tmp_path / "res")  # the URL points at a closed local port
    msg = str(ei.value)
    assert "HOPLIB_DATA_DIR" in msg and "sha256" in msg and "download" in msg
    assert not (tmp_path / "res" / "eros001708.tab").exists()


def test_undeclared_file():
    with pytest.raises(DataError, match="not declared"):
        locate("foo.tab", FILES)
