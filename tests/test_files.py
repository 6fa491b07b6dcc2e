"""fictload.files: reading text and YAML/JSON with clear errors, atomic writes that leave
nothing behind when they fail, and the view's sources."""

from __future__ import annotations

import os

import pytest

from fictload.exceptions import FileError
from fictload.files import parse_structured, read_structured_file, read_text, write_text_atomic


def test_reading_a_folder_says_so(tmp_path):
    with pytest.raises(FileError, match="is a folder, not a file") as info:
        read_text(tmp_path)
    assert info.value.source == str(tmp_path)


def test_not_utf8_names_the_byte_and_line(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_bytes(b"a: 1\nb: caf\xe9\n")
    with pytest.raises(FileError, match=r"not UTF-8 text \(byte 0xe9 on line 2\)"):
        read_text(path)


@pytest.mark.parametrize(("text", "json_format", "message"), [
    ('{"a": 1, "a": 2}', True, "not valid JSON: duplicate key 'a'"),
    ('{"a": 1,}', True, "not valid JSON: .* on line 1, column 9"),
    ("[" * 100_000 + "]" * 100_000, True, "nested too deeply to parse"),
    ("a: 1\na: 2\n", False, "duplicate key 'a'.*line 2"),
    ("a: [1, 2\n", False, "not valid YAML: .*line"),
])
def test_bad_structured_text_names_what_is_wrong(text, json_format, message):
    with pytest.raises(FileError, match=message) as info:
        parse_structured(text, "f", json_format)
    assert str(info.value).startswith("f: ")


def test_yaml_merge_keys_and_nested_mappings_still_parse():
    text = "base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  y: 3\n"
    assert parse_structured(text, "f") == {"base": {"x": 1, "y": 2},
                                           "other": {"x": 1, "y": 3}}


def test_an_unhashable_yaml_key_is_a_file_error():
    with pytest.raises(FileError, match="not valid YAML"):
        parse_structured("? [1, 2]\n: 3\n", "f")


def test_json_is_chosen_by_the_suffix(tmp_path):
    (tmp_path / "a.json").write_text('{"k": [1, 2]}')
    (tmp_path / "a.yaml").write_text("k: [1, 2]\n")
    assert read_structured_file(tmp_path / "a.json") == read_structured_file(
        tmp_path / "a.yaml") == {"k": [1, 2]}


def test_atomic_write_keeps_the_mode_of_the_file_it_replaces(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    os.chmod(path, 0o640)
    write_text_atomic(path, "new")
    assert path.read_text() == "new" and (path.stat().st_mode & 0o777) == 0o640
    fresh = write_text_atomic(tmp_path / "fresh.txt", "x")
    umask = os.umask(0)
    os.umask(umask)
    assert (fresh.stat().st_mode & 0o777) == 0o666 & ~umask


@pytest.mark.parametrize("error", [OSError(28, "No space left on device"),
                                   KeyboardInterrupt()])
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, error):
    path = tmp_path / "out.txt"
    path.write_text("old")

    def replace(src, dst):
        raise error

    monkeypatch.setattr(os, "replace", replace)
    if isinstance(error, OSError):
        with pytest.raises(FileError, match=r"out.txt: cannot write \(No space left on device\)"):
            write_text_atomic(path, "new")
    else:
        with pytest.raises(KeyboardInterrupt):
            write_text_atomic(path, "new")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_writing_into_a_missing_folder_or_onto_a_folder_fails_cleanly(tmp_path):
    with pytest.raises(FileError, match="is a folder; give a file name"):
        write_text_atomic(tmp_path, "x")
    (tmp_path / "afile").write_text("")
    with pytest.raises(FileError, match="afile is a file, not a folder"):
        write_text_atomic(tmp_path / "afile" / "x.txt", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
