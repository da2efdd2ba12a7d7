"""A derived result (a summary recomputed from stored runs) is rewritten only when it is the same;
a different earlier one is kept beside it."""
import json

from postprocess.results_io import move_aside, write_result


def test_same_result_is_rewritten_in_place(tmp_path):
    p = tmp_path / "summary.json"
    assert write_result(p, {"a": 1}) is None
    assert write_result(p, {"a": 1}) is None
    assert [q.name for q in tmp_path.iterdir()] == ["summary.json"]


def test_a_different_earlier_result_is_kept_with_its_content(tmp_path, capsys):
    p = tmp_path / "summary.json"
    write_result(p, {"chosen_radius": 4.0})
    kept = write_result(p, {"chosen_radius": 3.33})
    assert kept is not None and kept.name.startswith("summary.json.old-")
    assert json.loads(kept.read_text()) == {"chosen_radius": 4.0}
    assert json.loads(p.read_text()) == {"chosen_radius": 3.33}
    assert str(kept) in capsys.readouterr().out   # said, not silent


def test_volatile_keys_alone_do_not_keep_a_copy(tmp_path):
    p = tmp_path / "summary.json"
    write_result(p, {"verdict": "no gap", "wall_time_s": 10.0}, volatile=("wall_time_s",))
    assert write_result(p, {"verdict": "no gap", "wall_time_s": 12.5}, volatile=("wall_time_s",)) is None
    assert json.loads(p.read_text())["wall_time_s"] == 12.5
    assert write_result(p, {"verdict": "attributed", "wall_time_s": 9.0}, volatile=("wall_time_s",)) is not None


def test_text_results_compare_as_text(tmp_path):
    p = tmp_path / "summary.md"
    write_result(p, "| a |\n")
    assert write_result(p, "| a |\n") is None
    assert write_result(p, "| b |\n").read_text() == "| a |\n"


def test_a_finished_folder_moved_aside_is_named(tmp_path, capsys):
    """A determination's or prediction's folder, kept before the new one is written: said, with its new name."""
    out = tmp_path / "paper-wc0.9-to-paper-wc0.6"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    kept = move_aside(out)
    assert not out.exists() and (kept / "summary.json").read_text() == "{}"
    assert str(kept) in capsys.readouterr().out
    assert move_aside(out) is None and capsys.readouterr().out == ""   # nothing there: nothing said
