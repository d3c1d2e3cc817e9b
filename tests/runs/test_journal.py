"""The journal's checks, line by line: what --resume accepts, what it refuses (naming the line), what --force drops,
and what a plain rerun refuses to destroy. The CLI-level cases with real runs are in test_safety.py."""

import json

import numpy as np
import pytest

from dgrasp.runs import journal
from dgrasp.runs.journal import JournalError

A, B = "aaaaaaaaaaaa", "bbbbbbbbbbbb"


def record(trial, config=A, success=True, reason=""):
    row = {"trial": trial, "seed": 7, "path": "linear", "speed": 0.2, "success": success, "failure_reason": reason}
    return {"config": config, "trial": trial, "grid": {}, "row": row}


def write(folder, *lines, end="\n"):
    text = "\n".join(json.dumps(x) if isinstance(x, dict) else x for x in lines)
    (folder / journal.NAME).write_text(text + end)
    return folder / journal.NAME


def test_a_good_journal_is_kept_whole(tmp_path):
    write(tmp_path, record(0), record(1, success=False, reason="missed"), record(0, config=B))
    prepared = journal.prepare(tmp_path, {A, B}, 3, resume=True, force=False)
    assert [(r["config"], r["trial"]) for r in prepared.records] == [(A, 0), (A, 1), (B, 0)]
    assert prepared.notes == []


def test_an_unfinished_last_line_is_dropped_and_reported(tmp_path):
    path = write(tmp_path, record(0), json.dumps(record(1))[:30], end="")
    prepared = journal.prepare(tmp_path, {A}, 3, resume=True, force=False)
    assert [r["trial"] for r in prepared.records] == [0]
    assert "line 2" in prepared.notes[0] and "unfinished" in prepared.notes[0]
    assert path.read_text() == journal.dumps(record(0)) + "\n"


DAMAGE = {
    "corrupt line in the middle": ([record(0), '{"config": "aaaa', record(2)], 2, "not valid JSON"),
    "a complete but corrupt last line": ([record(0), record(1), "}{"], 3, "not valid JSON"),
    "not an object": ([record(0), "[1, 2]"], 2, "not a JSON object"),
    "missing row": ([{"config": A, "trial": 0, "grid": {}}], 1, "missing row"),
    "missing success": ([{**record(0), "row": {"trial": 0, "failure_reason": ""}}], 1, "missing row.success"),
    "trial as a string": ([{**record(0), "trial": "0"}], 1, "trial is str"),
    "trial as a bool": ([{**record(0), "trial": True, "row": {**record(0)["row"], "trial": True}}], 1, "expected int"),
    "success as a string": ([{**record(0), "row": {**record(0)["row"], "success": "yes"}}], 1, "row.success is str"),
    "success with a failure reason": ([record(0, reason="missed")], 1, "a success with failure_reason"),
    "failure with no reason": ([record(0, success=False, reason="")], 1, "not one of dgrasp's reasons"),
    "row of another trial": ([{**record(0), "row": record(1)["row"]}], 1, "differs from trial 0"),
    "negative trial": ([record(-1)], 1, "outside 0..2"),
    "duplicate": ([record(0), record(1), record(0)], 3, "again (first at line 1)"),
    "another spec": ([record(0), record(1, config=B)], 2, "another spec"),
}


@pytest.mark.parametrize("case", DAMAGE)
def test_a_damaged_journal_is_refused_naming_the_line(tmp_path, case):
    lines, number, fragment = DAMAGE[case]
    path = write(tmp_path, *lines)
    before = path.read_bytes()
    with pytest.raises(JournalError) as err:
        journal.prepare(tmp_path, {A}, 3, resume=True, force=False)
    message = str(err.value)
    assert f"line {number}:" in message and fragment in message and "\n" not in message
    assert path.read_bytes() == before


def test_a_malformed_success_is_never_counted(tmp_path):
    write(tmp_path, record(0), {**record(1), "row": {**record(1)["row"], "success": "true"}})
    s = journal.scan(tmp_path / journal.NAME, {A}, 3)
    assert [r["trial"] for r in s.records] == [0]
    assert [p.line for p in s.problems] == [2]


def test_trials_smaller_than_on_disk_is_an_error_that_names_the_count(tmp_path):
    write(tmp_path, *(record(i) for i in range(25)))
    with pytest.raises(JournalError, match=r"line 21: trial 20 is outside 0..19 \(--trials 20\).* --trials 25 or more"):
        journal.prepare(tmp_path, {A}, 20, resume=True, force=False)


def test_force_drops_bad_lines_and_keeps_the_old_journal(tmp_path):
    path = write(tmp_path, record(0), "garbage", record(1, config=B), record(2))
    before = path.read_text()
    prepared = journal.prepare(tmp_path, {A}, 3, resume=True, force=True)
    assert [r["trial"] for r in prepared.records] == [0, 2]
    assert (tmp_path / journal.BACKUP).read_text() == before
    assert [json.loads(x)["trial"] for x in path.read_text().splitlines()] == [0, 2]
    assert "dropped 2 bad lines" in prepared.notes[0]


def test_a_plain_rerun_refuses_to_destroy_finished_trials(tmp_path):
    path = write(tmp_path, record(0), record(1))
    with pytest.raises(JournalError, match=r"^2 finished trials in .*; --resume to continue, --force to start over$"):
        journal.prepare(tmp_path, {A}, 3, resume=False, force=False)
    assert path.is_file()
    prepared = journal.prepare(tmp_path, {A}, 3, resume=False, force=True)
    assert prepared.records == [] and not path.exists() and (tmp_path / journal.BACKUP).is_file()


def test_a_folder_with_only_trials_csv_is_protected_too(tmp_path):
    (tmp_path / "trials.csv").write_text("trial,success\n0,True\n1,False\n")
    with pytest.raises(JournalError, match=r"2 finished trials .*no journal.*; --force to start over$") as refused:
        journal.prepare(tmp_path, {A}, 3, resume=False, force=False)
    assert "--resume" not in str(refused.value)  # --resume would be refused: it is not suggested
    with pytest.raises(JournalError, match="no journal"):
        journal.prepare(tmp_path, {A}, 3, resume=True, force=False)


def test_a_dry_look_changes_nothing(tmp_path):
    path = write(tmp_path, record(0), "garbage", record(1), json.dumps(record(2))[:9], end="")
    before = path.read_bytes()
    prepared = journal.prepare(tmp_path, {A}, 3, resume=True, force=True, write=False)
    assert [r["trial"] for r in prepared.records] == [0, 1]
    assert path.read_bytes() == before and not (tmp_path / journal.BACKUP).exists()


def test_the_rerun_refusal_counts_valid_records_not_lines(tmp_path):
    write(tmp_path, "garbage")
    with pytest.raises(JournalError, match=r"1 line, none a finished trial; --force to start over$"):
        journal.prepare(tmp_path, {A}, 3, resume=False, force=False)
    write(tmp_path, record(0), "garbage", "[1, 2]", record(1))
    with pytest.raises(JournalError, match=r"^2 finished trials .*cannot be resumed as it is.*line 2") as refused:
        journal.prepare(tmp_path, {A}, 3, resume=False, force=False)
    assert "--resume to continue" not in str(refused.value)  # a bare --resume would be refused
    prepared = journal.prepare(tmp_path, {A}, 3, resume=True, force=True, write=False)  # what it suggests works
    assert [r["trial"] for r in prepared.records] == [0, 1]


def test_an_empty_journal_protects_nothing_and_replaces_no_backup(tmp_path):
    (tmp_path / journal.BACKUP).write_text(json.dumps(record(0)) + "\n")  # what an earlier --force kept
    write(tmp_path, end="")
    prepared = journal.prepare(tmp_path, {A}, 3, resume=False, force=False)
    assert prepared.records == [] and prepared.notes == [] and not (tmp_path / journal.NAME).exists()
    assert (tmp_path / journal.BACKUP).read_text() == json.dumps(record(0)) + "\n"


def test_a_journal_of_another_spec_suggests_no_resume(tmp_path):
    write(tmp_path, record(0, config=B), record(1, config=B))
    with pytest.raises(JournalError, match=r"of another spec.*; --force to start over$"):
        journal.prepare(tmp_path, {A}, 3, resume=False, force=False)


def test_append_refuses_a_trial_already_in_the_journal_by_any_writer(tmp_path):
    path = tmp_path / journal.NAME
    with journal.Journal(path) as mine:
        assert mine.append(record(0))
        assert not mine.append(record(0))
        with open(path, "a") as other:  # another process appends trial 1 behind this writer's back
            other.write(json.dumps(record(1)) + "\n")
        assert not mine.append(record(1)) and mine.append(record(1, config=B))
    assert [(r["config"], r["trial"]) for r in journal.scan(path, {A, B}, 3).records] == [(A, 0), (A, 1), (B, 1)]


def test_a_trials_csv_with_no_rows_protects_nothing(tmp_path):
    (tmp_path / "trials.csv").write_text("\n")  # what a run that stopped before its first trial leaves
    assert journal.prepare(tmp_path, {A}, 3, resume=False, force=False).records == []


@pytest.mark.parametrize(
    "edit",
    [
        lambda r: r["row"].update(success=False, failure_reason="missed"),
        lambda r: r["row"].__setitem__("seed", 8),
        lambda r: r["row"].__setitem__("evil", 1),  # a column no trial has
        lambda r: r.__setitem__("grid", {"path.speed": 0.3}),
        lambda r: r["row"].__setitem__("speed", float("inf")),
    ],
)
def test_a_record_edited_by_hand_is_refused_naming_its_line(tmp_path, edit):
    lines = [json.loads(journal.dumps(record(t))) for t in range(3)]
    edit(lines[1])
    write(tmp_path, *[journal.dumps(r) if i != 1 else json.dumps(r) for i, r in enumerate(lines)])
    with pytest.raises(JournalError, match=r"line 2: changed since it was written"):
        journal.prepare(tmp_path, {A}, 3, resume=True, force=False)
    prepared = journal.prepare(tmp_path, {A}, 3, resume=True, force=True, write=False)
    assert [r["trial"] for r in prepared.records] == [0, 2]


def test_a_written_record_reads_back_as_written_and_passes_its_check(tmp_path):
    rec = record(0)
    rec["row"].update(grasp_time=float("nan"), pred_error=np.float64(0.1) / 3, plans=np.int64(4), ok=np.bool_(True))
    with journal.Journal(tmp_path / journal.NAME) as writer:
        writer.append(rec)
    (back,) = journal.scan(tmp_path / journal.NAME, {A}, 1).records
    assert not journal.edited(back) and journal.dumps(back) == (tmp_path / journal.NAME).read_text().strip()


def test_a_line_nested_too_deeply_is_a_bad_line_not_a_crash(tmp_path):
    write(tmp_path, record(0), "[" * 100_000 + "]" * 100_000)
    with pytest.raises(JournalError, match=r"line 2: not valid JSON \(nested too deeply\)"):
        journal.prepare(tmp_path, {A}, 3, resume=True, force=False)
