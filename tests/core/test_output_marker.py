"""The output marker is data, not authority, and generate's folders are refused below them too.

A forged ``.fxtsym-output.json`` listing ``../victim.txt``, an absolute path, a user's own file or a
link must make the command refuse in one line and delete nothing; any folder below a folder
holding a generate manifest (also through a symbolic link) is refused as an output of anything but
``generate``, with and without ``--force``.  The references are the file system itself: what exists
before and after.
"""
import json
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import REPO, require_tool
from fuzz import FUZZ

from fxtsym.cli import main
from fxtsym.core.errors import InputError
from fxtsym.core.files import GENERATE_MANIFEST, GENERATOR_ID, OUTPUT_MARKER, OutputFolder

SIM = ["simulate", "--duration", "0.05", "--no-step-check", "--no-figures", "--quiet"]


def _tree(root):
    """{relative path: bytes or 'link -> target' or 'dir'} of everything under root."""
    out = {}
    for dirpath, dirs, files in os.walk(root):
        for n in dirs + files:
            p = os.path.join(dirpath, n)
            rel = os.path.relpath(p, root)
            if os.path.islink(p):
                out[rel] = "link -> " + os.readlink(p)
            elif os.path.isdir(p):
                out[rel] = "dir"
            else:
                with open(p, "rb") as fh:
                    out[rel] = fh.read()
    return out


def _forge(folder, files, command="simulate"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / OUTPUT_MARKER).write_text(json.dumps({"command": command, "writer": "fxtsym", "files": files}))


def _one_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err[0]
    return err[0]


@pytest.mark.parametrize("name", ["../victim.txt", "ABS", "sub/../../victim.txt", "", ".", "..", OUTPUT_MARKER,
                                  "notes.txt", 7, None, ["metrics.json"]])
def test_a_forged_marker_is_refused_and_nothing_is_deleted(tmp_path, name):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    if name == "ABS":
        name = str(victim)
    _forge(out, [name, "metrics.json"])
    (out / "notes.txt").write_text("the user's own file")
    (out / "metrics.json").write_text("{}")
    before = _tree(tmp_path)
    for force in (False, True):
        with pytest.raises(InputError, match="marker"):
            OutputFolder(out, "simulate", force=force)
        assert _tree(tmp_path) == before


def test_the_cli_refuses_a_forged_marker_in_one_line(tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    _forge(out, ["../victim.txt"])
    before = _tree(tmp_path)
    assert main(SIM + ["--out", str(out)]) == 2
    _one_line(capsys, OUTPUT_MARKER, "'../victim.txt'", "nothing was deleted")
    assert _tree(tmp_path) == before


def test_a_link_of_a_listed_name_is_not_followed_or_deleted(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    _forge(out, ["trajectory.csv", "sweeps.md"])
    (out / "trajectory.csv").symlink_to(victim)
    (out / "sweeps.md").mkdir()
    f = OutputFolder(out, "simulate")
    f.finish()                                   # neither listed name was written again: both would be "stale"
    assert victim.read_text() == "precious"
    assert (out / "trajectory.csv").is_symlink() and (out / "sweeps.md").is_dir()


@pytest.mark.parametrize("text", ["{not json", "[]", '{"files": "metrics.json", "command": "simulate"}',
                                  '{"files": []}', "\u00ff"])
def test_a_damaged_marker_is_refused(tmp_path, text):
    out = tmp_path / "out"
    out.mkdir()
    (out / OUTPUT_MARKER).write_text(text)
    with pytest.raises(InputError, match="marker"):
        OutputFolder(out, "simulate", force=True)
    assert sorted(os.listdir(out)) == [OUTPUT_MARKER]


def test_a_marker_that_is_a_link_or_a_folder_is_refused(tmp_path):
    elsewhere = tmp_path / "m.json"
    elsewhere.write_text(json.dumps({"command": "simulate", "files": []}))
    for kind in ("link", "dir"):
        out = tmp_path / kind
        out.mkdir()
        if kind == "link":
            (out / OUTPUT_MARKER).symlink_to(elsewhere)
        else:
            (out / OUTPUT_MARKER).mkdir()
        with pytest.raises(InputError, match="not a regular file"):
            OutputFolder(out, "simulate", force=True)


def test_a_genuine_marker_still_cleans_its_own_stale_files(tmp_path):
    out = tmp_path / "out"
    f = OutputFolder(out, "simulate")
    f.write_text("claims.md", "x")
    f.write_text("sweeps.md", "y")
    f.finish()
    g = OutputFolder(out, "simulate")
    g.write_text("claims.md", "x2")
    g.finish()
    assert sorted(os.listdir(out)) == [OUTPUT_MARKER, "claims.md"]


plain = st.sampled_from(["../victim.txt", "/etc/passwd", "metrics.json", "a/b", "..", ".", "trajectory.npz",
                         "fig2_x.png", "victim.txt", OUTPUT_MARKER, ".fxtsym-tmp-x", "sub/metrics.json"])
names = st.one_of(plain, st.text(max_size=30), st.integers(), st.none(), st.floats(allow_nan=True),
                  st.lists(st.text(max_size=3), max_size=2))
json_values = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=20)),
                           lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                                         max_size=4), max_leaves=12)


def _fuzz_folder(root, marker_text):
    (root / "victim.txt").write_text("precious")
    out = root / "out"
    out.mkdir()
    (out / "victim.txt").write_text("mine")
    (out / "metrics.json").write_text("{}")
    (out / OUTPUT_MARKER).write_text(marker_text)
    return out


def _fuzz_once(root, marker_text, force):
    """The folder is refused with a one-line InputError and nothing changed, or accepted; after finish() every
    file outside the folder is intact, and inside only metrics.json (a file simulate writes) may be gone."""
    out = _fuzz_folder(root, marker_text)
    before = _tree(root)
    try:
        f = OutputFolder(out, "simulate", force=force)
    except InputError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 1000
        assert _tree(root) == before
        return
    f.finish()
    after = _tree(root)
    assert set(before) - set(after) <= {"out/metrics.json"}
    assert after["victim.txt"] == b"precious" and after["out/victim.txt"] == b"mine"


@FUZZ
@given(files=st.lists(st.one_of(plain, names), min_size=1, max_size=6))
def test_fuzz_the_markers_files(tmp_path_factory, files):
    for force in (False, True):
        root = tmp_path_factory.mktemp("fuzz")
        _fuzz_once(root, json.dumps({"command": "simulate", "writer": "fxtsym", "files": files}), force)


@FUZZ
@given(marker=json_values, force=st.booleans())
def test_fuzz_the_markers_shape(tmp_path_factory, marker, force):
    _fuzz_once(tmp_path_factory.mktemp("fuzz"), json.dumps(marker), force)


# ----------------------------------------------------------------------------- generated/
def _generated(tmp_path):
    gen = tmp_path / "gen"
    gen.mkdir()
    (gen / GENERATE_MANIFEST).write_text(json.dumps({"generator": GENERATOR_ID}))
    (gen / "double").mkdir()
    return gen


@pytest.mark.parametrize("below", ["double", "double/new", "new/deeper"])
def test_every_folder_below_generated_is_refused(tmp_path, below):
    gen = _generated(tmp_path)
    before = _tree(tmp_path)
    for command in ("simulate", "verify", "run", "campaign"):
        for force in (False, True):
            with pytest.raises(InputError, match="only `fxtsym generate` writes there or below"):
                OutputFolder(gen / below, command, force=force)
    assert _tree(tmp_path) == before


def test_a_link_into_generated_is_refused(tmp_path):
    gen = _generated(tmp_path)
    (tmp_path / "link").symlink_to(gen / "double")
    (tmp_path / "link_up").symlink_to(gen)
    before = _tree(tmp_path)
    for out in (tmp_path / "link", tmp_path / "link" / "x", tmp_path / "link_up" / "double"):
        with pytest.raises(InputError, match="generate"):
            OutputFolder(out, "simulate", force=True)
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("cmd", [SIM, ["verify"]])
def test_the_cli_refuses_below_the_repositorys_generated(tmp_path, capsys, cmd):
    require_tool("gcc", "gcc")
    gen = REPO / "generated"
    before = _tree(gen)
    for out in (gen / "double", gen / "double" / "new"):
        assert main(cmd + ["--out", str(out), "--force"]) == 2
        _one_line(capsys, "only `fxtsym generate` writes there or below")
    assert _tree(gen) == before


def test_a_subfolder_that_is_a_link_is_refused(tmp_path):
    """A command's subfolder (run's stages, a campaign's parts/) that is a link would lead the writes out."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    f = OutputFolder(out, "campaign")
    f.subfolder("parts").mkdir()
    f.finish()
    os.rmdir(out / "parts")
    (out / "parts").symlink_to(elsewhere)
    g = OutputFolder(out, "campaign")
    with pytest.raises(InputError, match="symbolic link"):
        g.subfolder("parts")
    assert list(elsewhere.iterdir()) == []
