"""The standalone checkers' exit statuses on files they cannot use: one line, a documented status, no traceback.

``verify/check_certificate.py``: 0 verified, 1 a claim not verified, 2 a file that cannot be read as a
certificate.  ``verify/check_generated.py``: 0 everything holds, 1 otherwise (a FAIL line names what).
Unreadable is a folder where the file should be (the tests run as root in CI, where permission bits do
not stop a read); garbage is bytes that are not UTF-8, text that is not JSON, and JSON of the wrong shape.
"""
import json
import shutil
import subprocess
import sys

import pytest

from conftest import REPO

CHECK_CERT = REPO / "verify" / "check_certificate.py"
CHECK_GEN = REPO / "verify" / "check_generated.py"

BAD_CONTENTS = {
    "empty": b"",
    "not_utf8": b"\xff\xfe\x00garbage\x80",
    "not_json": b"{ lambda = 3 }",
    "json_list": b"[1, 2, 3]",
    "json_number": b"3",
    "json_null": b"null",
}


def _run(script, *args):
    return subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True, timeout=120)


def _assert_one_line_no_traceback(r):
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    err = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(err) <= 1, r.stderr


@pytest.mark.parametrize("kind", sorted(BAD_CONTENTS))
def test_check_certificate_refuses_garbage_with_status_2(tmp_path, kind):
    path = tmp_path / "cert.json"
    path.write_bytes(BAD_CONTENTS[kind])
    r = _run(CHECK_CERT, path)
    _assert_one_line_no_traceback(r)
    assert r.returncode == 2, (kind, r.returncode, r.stdout, r.stderr)
    assert str(path) in r.stderr


def test_check_certificate_refuses_an_unreadable_or_missing_file_with_status_2(tmp_path):
    folder = tmp_path / "cert.json"
    folder.mkdir()
    for path in (folder, tmp_path / "missing.json"):
        r = _run(CHECK_CERT, path)
        _assert_one_line_no_traceback(r)
        assert r.returncode == 2 and str(path) in r.stderr


@pytest.mark.parametrize("cert", [{}, {"lambda": "three"}, {"lambda": 3.0, "positive": True, "boxes": "all"},
                                  {"lambda": 3.0, "positive": True, "boxes": [[0, 1]]},
                                  {"lambda": None, "positive": False, "counterexample": "x"}])
def test_check_certificate_does_not_verify_a_malformed_certificate(tmp_path, cert):
    path = tmp_path / "cert.json"
    path.write_text(json.dumps(cert))
    r = _run(CHECK_CERT, path)
    _assert_one_line_no_traceback(r)
    assert r.returncode in (1, 2), (cert, r.returncode, r.stdout)
    assert "NOT VERIFIED" in r.stdout or r.returncode == 2


@pytest.fixture()
def folder(tmp_path):
    dest = tmp_path / "gen"
    shutil.copytree(REPO / "generated", dest)
    return dest


@pytest.mark.parametrize("kind", sorted(BAD_CONTENTS))
def test_check_generated_fails_on_a_garbage_manifest(folder, kind):
    (folder / "manifest.json").write_bytes(BAD_CONTENTS[kind])
    r = _run(CHECK_GEN, folder)
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    assert r.returncode == 1 and "FAIL" in r.stdout, (kind, r.stdout, r.stderr)


def test_check_generated_fails_on_an_unreadable_manifest_and_header(folder):
    (folder / "double" / "fxt.h").unlink()
    (folder / "double" / "fxt.h").mkdir()
    r = _run(CHECK_GEN, folder)
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    assert r.returncode == 1 and "FAIL" in r.stdout
    (folder / "manifest.json").unlink()
    (folder / "manifest.json").mkdir()
    r = _run(CHECK_GEN, folder)
    assert "Traceback" not in r.stderr and r.returncode == 1 and "FAIL" in r.stdout


@pytest.mark.parametrize("manifest", [
    {"artifacts": "all"}, {"artifacts": [{"path": 3}]}, {"artifacts": [{"sha256": "x"}]},
    {"sources": [{"path": "a"}]}, {"layout": {"params": [{"size": "big"}]}}, {"layout": []},
    {"artifacts": [{"path": "../../etc/passwd", "sha256": "0" * 64}]},
])
def test_check_generated_fails_on_a_manifest_of_the_wrong_shape(folder, manifest):
    (folder / "manifest.json").write_text(json.dumps(manifest))
    r = _run(CHECK_GEN, folder)
    assert "Traceback" not in r.stderr, (manifest, r.stderr[-2000:])
    assert r.returncode == 1 and "FAIL" in r.stdout, (manifest, r.stdout)


def test_check_generated_on_a_missing_folder(tmp_path):
    r = _run(CHECK_GEN, tmp_path / "nothing")
    assert "Traceback" not in r.stderr and r.returncode == 1 and "FAIL" in r.stdout
