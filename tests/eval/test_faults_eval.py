"""armsight eval faults: a cell or two against the emulator, and how a cell's end is judged."""

import json

from armsight.cli.main import main
from armsight.eval.faults import Cell, Fault, classify, matrix, servos_stopped


def test_the_matrix_is_each_rate_fault_at_three_levels_and_the_one_off_faults():
    labels = [f.label for f in matrix()]
    assert labels == ["drop/0", "drop/0.1", "drop/0.3", "corrupt/0", "corrupt/0.1", "corrupt/0.3", "garbage/0",
                      "garbage/0.1", "garbage/0.3", "delay/0.2", "reset/2", "vanish"]
    assert Fault("reset", 2.0).emulator_flags("move") == ["--reset", "move:1", "--reset-for", "2"]


def test_a_move_at_ten_percent_drops_completes_and_a_vanished_port_stops_cleanly(capsys):
    assert main(["eval", "faults", "--json", "--cells", "move/[dv]*[1h]", "--timeout", "120"]) == 0
    res = json.loads(capsys.readouterr().out)
    cells = {(c["fault"], c["level"]): c for c in res["cells"]}
    assert set(cells) == {("drop", 0.1), ("vanish", None)}
    assert cells[("drop", 0.1)]["result"] == "completed" and cells[("drop", 0.1)]["servos_stopped"] is True
    gone = cells[("vanish", None)]
    assert gone["result"] == "stopped" and gone["rc"] == 2 and "the device is gone" in gone["error"]
    assert res["failed"] == 0 and res["all_10pct_completed"] is True


def _judge(rc, stderr, stopped=True, timed_out=False, command="move", summary=None, vanished=False):
    cell = Cell(command, "drop", 0.1, rc=rc)
    classify(cell, timed_out=timed_out, stderr=stderr, summary=summary, vanished=vanished, stopped=stopped)
    return cell.result


def test_a_cell_fails_on_a_hang_a_traceback_or_servos_left_moving():
    assert _judge(0, "") == "completed"
    assert _judge(2, "armsight: error: servo 3 did not answer\n") == "stopped"
    assert _judge(None, "", timed_out=True) == "failed"
    assert _judge(1, "Traceback (most recent call last):\n  ...\nValueError: x\n") == "failed"
    assert _judge(2, "armsight: error: x\n", stopped=False) == "failed"
    assert _judge(2, "armsight: error: gone\n", stopped=False, vanished=True) == "stopped"
    assert _judge(2, "something odd\n") == "failed"
    assert _judge(0, "", command="run", summary={"ended": "duration"}) == "failed"
    assert _judge(3, "armsight: warning: the run's 8 s ran out while ...\n", command="run") == "stopped"


def test_servos_count_as_stopped_when_a_stop_follows_the_last_move():
    rx = [{"event": "rx", "cmd": c} for c in ("ServoRead", "ServoMove", "ServoStop")]
    assert servos_stopped(rx) and servos_stopped(rx[:1])
    assert not servos_stopped(rx[:2]) and not servos_stopped(rx + [{"event": "rx", "cmd": "ServoMove"}])
