"""The command line: SPEC.md's contract, exit codes and one-line errors."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flyswatter.cli import build_parser, main
from flyswatter.simulation.record import load_record

DEMO = ["--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0"]
JSON_KEYS = {
    "mode",
    "fly",
    "basket",
    "status",
    "hit",
    "contact_time",
    "landing",
    "error",
    "in_basket",
    "plan_time_ms",
}


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """The installed entry point, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "flyswatter.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_swat_seed_json_reports_hit_and_landing(tmp_path):
    """The issue's demo command prints SPEC's JSON keys with a hit and a landing."""
    record_path = tmp_path / "demo.npz"
    done = run_cli("swat", "--mode", "seed", *DEMO, "--json", "--record", str(record_path))
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data.keys() >= JSON_KEYS
    assert data["mode"] == "seed"
    assert data["hit"] is True
    assert data["status"] == "landed"
    assert len(data["landing"]) == 3
    assert data["landing"][2] == pytest.approx(0.02)
    record = load_record(record_path)
    assert record.contact_index >= 0
    assert np.allclose(record.fly, [0.5, 0.5, 0.5])


def test_swat_summary_is_human_readable(capsys):
    """Without --json the summary names the contact and the landing."""
    assert main(["swat", "--mode", "seed", *DEMO]) == 0
    out = capsys.readouterr().out
    assert "contact at" in out
    assert "landed at" in out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--fly", "0.5", "0.5", "0", "--basket", "2", "-2", "0"], "into the ground"),
        (["--fly", "0.76", "0.2", "-0.76", "--basket", "3", "-2", "0"], "into the ground"),
        (["--fly", "0.1", "0", "0.1", "--basket", "2", "-2", "0"], "base sphere"),
        (["--fly", "nan", "0", "0.5", "--basket", "2", "-2", "0"], "not a finite number"),
        (["--fly", "0.5", "0.5", "inf", "--basket", "2", "-2", "0"], "not a finite number"),
        (["--fly", "0.5", "0.5", "0_5", "--basket", "2", "-2", "0"], "'0_5' is not a number"),
        ([*DEMO, "--seed", "1_0"], "'1_0' is not a whole number"),
        ([*DEMO, "--gravity", "-inf"], "argument --gravity: '-inf' is not a finite number"),
        (["--fly", "0.5", "-NaN", "0.5", "--basket", "2", "-2", "0"], "'-NaN' is not a finite"),
        ([*DEMO, "--gravity", "0"], "must be negative"),
        ([*DEMO, "--gravity", "9.81"], "must be negative"),
        (["--fly", "0.5", "0.5", "0.5", "--basket", "2", "-2", "0.3"], "basket z"),
        (["--fly", "0.5", "0.5", "--basket", "2", "-2", "0"], "error"),
        ([*DEMO, "--mode", "fast"], "invalid choice"),
        ([*DEMO, "--impact", "mirror", "--restitution", "2"], "restitution"),
        ([*DEMO, "--gravity=-1e300"], "out of range"),
        ([*DEMO, "--gravity=-1e-300"], "out of range"),
        (["--fly", "0.5", "0.5", "0.5", "--basket", "1e300", "0", "0"], "too far out"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle):
    """Refused input: exit 2, one line on stderr, no traceback, nothing on stdout."""
    done = run_cli("swat", "--mode", "seed", *args)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert needle in lines[0]
    assert "Traceback" not in done.stderr


def test_batch_writes_one_row_per_scenario(tmp_path):
    """batch repeats the input columns and adds the result fields, bad rows included."""
    source = tmp_path / "in.csv"
    source.write_text(
        "fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n0.5,0.5,0.5,2,-2,0\n0.63,0.63,-0.63,3,-2,0\n"
    )
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target), "--mode", "seed", "--jobs", "2"]) == 0
    rows = list(csv.DictReader(target.open()))
    assert len(rows) == 2
    assert rows[0]["fly_x"] == "0.5"
    assert rows[0]["status"] == "landed"
    assert rows[0]["hit"] == "True"
    assert rows[1]["status"] == "invalid"
    assert "into the ground" in rows[1]["reason"]


def test_batch_missing_column_is_refused(tmp_path, capsys):
    """A CSV without SPEC's columns is bad input (exit 2)."""
    source = tmp_path / "in.csv"
    source.write_text("x,y\n1,2\n")
    assert main(["batch", str(source), "-o", str(tmp_path / "o.csv")]) == 2
    assert "missing column" in capsys.readouterr().err


def test_batch_missing_file_is_refused(tmp_path, capsys):
    """A missing input file is one line and exit 2."""
    assert main(["batch", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o.csv")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_swat_precise_mirror_impact_json():
    """--impact mirror --restitution runs precise mode and lands in the basket."""
    done = run_cli(
        "swat", *DEMO, "--impact", "mirror", "--restitution", "0.7", "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["mode"] == "precise"
    assert data["in_basket"] is True
    assert data["error"] < 0.01


def test_swat_unreachable_is_exit_0_with_reason():
    """An unreachable fly is a simulation outcome (exit 0), with status and reason."""
    done = run_cli("swat", "--fly", "0", "0", "2.2", "--basket", "2", "-2", "0", "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["status"] == "unreachable"
    assert "out of reach" in data["reason"]
    assert data["hit"] is False
    # no run-up was searched (SPEC.md, "Optimised run-ups by IPOPT"): the fields are null
    assert [data[k] for k in ("run_up_lowest", "run_up_torque_ratio", "run_up_seconds")] == [
        None, None, None,
    ]  # fmt: skip


def test_closed_stdout_is_not_an_error():
    """A reader that goes away (`flyswatter ... | head`) ends the command quietly, exit 0."""
    process = subprocess.Popen(
        [sys.executable, "-m", "flyswatter.cli", "swat", "--mode", "seed", *DEMO],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    process.stdout.close()  # nobody reads the summary
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0
    assert b"Traceback" not in stderr
    assert b"error" not in stderr


def test_negative_numbers_in_scientific_notation_are_numbers():
    """-2e0 and -1e-1 are values, not options (Python 3.11's argparse takes them for flags)."""
    args = build_parser().parse_args(
        ["swat", "--fly", "0.5", "-5e-1", "0.5", "--basket", "-2e0", "-2", "0", "--gravity",
         "-1e-1"]
    )  # fmt: skip
    assert args.fly == [0.5, -0.5, 0.5]
    assert args.basket == [-2.0, -2.0, 0.0]
    assert args.gravity == -0.1


def test_numbers_with_underscores_are_refused():
    """Python reads 0_5 as 5 and 80_80 as 8080; the options take no underscores."""
    parser = build_parser()
    for argv in (["swat", *DEMO, "--gravity=-1_0"], ["view", "--port", "80_80"],
                 ["sweep", "--out", "s", "--n", "1_000"]):  # fmt: skip
        with pytest.raises(SystemExit) as exit_:
            parser.parse_args(argv)
        assert exit_.value.code == 2


def test_view_port_out_of_range_exits_2_before_serving():
    """`view --port 99999` is refused in one line, exit 2 (no server is started)."""
    done = run_cli("view", "--port", "99999")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "0..65535" in lines[0]


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b"\xff\xfe\x00garbage\n", "not UTF-8"),
        (b"x,y\n", "missing column"),  # a header and no rows: the columns are still checked
        (b"", "missing column"),
    ],
)
def test_batch_unreadable_csv_is_refused_in_one_line(tmp_path, content, needle):
    """A CSV that is not UTF-8, or lacks SPEC's columns even with no rows: exit 2, one line."""
    source = tmp_path / "in.csv"
    source.write_bytes(content)
    done = run_cli("batch", str(source), "-o", str(tmp_path / "o.csv"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], done.stderr
    assert not (tmp_path / "o.csv").exists()


def test_batch_reads_a_spreadsheet_byte_order_mark(tmp_path):
    """A UTF-8 byte-order mark before the header (a spreadsheet export) is not a column name."""
    source = tmp_path / "in.csv"
    source.write_text("\ufefffly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n0.5,0.5,0,2,-2,0\n")
    target = tmp_path / "out.csv"
    assert main(["batch", str(source), "-o", str(target)]) == 0
    rows = list(csv.DictReader(target.open()))
    assert len(rows) == 1 and rows[0]["status"] == "invalid"  # that fly is on the ground


def test_swat_fly_resting_on_the_basket_centre_is_unreachable(capsys):
    """A fly already where the throw would end: precise mode says so, exit 0."""
    assert main(["swat", "--fly", "1", "0", "0.02", "--basket", "1", "0", "0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "unreachable"
    assert "nothing to throw" in data["reason"]


@pytest.mark.parametrize("impact", ["transfer", "mirror"])
def test_swat_seed_with_the_basket_right_under_the_fly_runs_without_a_warning(impact):
    """A basket right under the fly: seed mode plans the drop, exit 0, nothing on stderr."""
    done = run_cli(
        "swat", "--fly", "0.5", "0.5", "0.5", "--basket", "0.5", "0.5", "0", "--mode", "seed",
        "--impact", impact, "--json",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    data = json.loads(done.stdout)
    assert data["status"] == "landed" and data["hit"] is True


def test_restitution_without_mirror_is_refused_before_any_work(tmp_path):
    """--restitution without --impact mirror would be ignored: swat, batch and sweep refuse
    it in one line, exit 2."""
    source = tmp_path / "in.csv"
    source.write_text("fly_x,fly_y,fly_z,basket_x,basket_y,basket_z\n0.5,0.5,0.5,2,-2,0\n")
    commands = [
        ["swat", *DEMO, "--restitution", "0.5"],
        ["batch", str(source), "-o", str(tmp_path / "o.csv"), "--restitution", "0.5"],
        ["sweep", "--n", "1", "--out", str(tmp_path / "s"), "--no-maps", "--restitution", "0.5"],
    ]
    for argv in commands:
        done = run_cli(*argv)
        assert done.returncode == 2, argv
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "--restitution is for --impact mirror" in lines[0], argv
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "s").exists()


def test_record_with_another_suffix_is_refused(tmp_path, capsys):
    """--record r.txt would be an npz under another name: refused before planning."""
    path = tmp_path / "r.txt"
    assert main(["swat", "--mode", "seed", *DEMO, "--record", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "PATH.npz" in err[0] and "PATH.mcap" in err[0]
    assert not path.exists()


def test_a_write_error_names_the_users_file_not_a_temporary(tmp_path, capsys):
    """An output that cannot be written is reported by the path given (no ``.part`` name)."""
    target = tmp_path / "missing" / "x.urdf"
    assert main(["urdf", "-o", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(target) in err[0] and ".part" not in err[0]


def test_sweep_into_a_file_is_refused_in_one_line_before_any_work(tmp_path, capsys):
    """`sweep --out afile` says so in one line, and runs no episode."""
    afile = tmp_path / "afile"
    afile.write_text("mine\n")
    assert main(["sweep", "--n", "2", "--no-maps", "--quiet", "--out", str(afile)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"flyswatter: error: --out {afile} is a file; give a folder (made if missing)"]
    assert afile.read_text() == "mine\n"


def test_every_swat_option_has_help():
    """`swat --help` explains every option, --fly and --basket included."""
    commands = next(a for a in build_parser()._actions if a.dest == "command")
    swat = commands.choices["swat"]
    assert all(action.help for action in swat._actions), [
        action.dest for action in swat._actions if not action.help
    ]


def test_swat_confirms_the_record_it_wrote(tmp_path):
    """--record prints one line on stderr naming the file, as --urscript and .mcap do."""
    path = tmp_path / "run.npz"
    done = run_cli("swat", "--mode", "seed", *DEMO, "--record", str(path))
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines() == [f"episode record -> {path}"]
    assert load_record(path).contact_index >= 0


def test_summary_gives_each_departures_size_and_tolerance(capsys):
    """The summary of a broken promise says by how much, and what the tolerance was."""
    import dataclasses

    from flyswatter.cli.swat import summary
    from flyswatter.model.scenario import Scenario
    from flyswatter.safety.promise import Breach, Departure
    from flyswatter.simulation.system import simulate

    result = simulate(Scenario((0.5, 0.5, 0.5), (2.0, -2.0, 0.0)))
    broken = dataclasses.replace(
        result,
        departures=[Departure.LANDING],
        departure_sizes=[Breach(Departure.LANDING, 2.1e-3, 1e-3)],
    )
    assert (
        "departed from its plan: landing 2.1 mm from the basket centre (tolerance 1 mm)"
        in summary(broken)
    )
    assert "kept its plan's promise" in summary(result)


@pytest.mark.parametrize(
    ("host", "needle"),
    [
        ("10.255.255.1", "not an address of this machine"),  # unroutable: no interface has it
        ("999.1.1.1", "not an IP address or a known host name"),
    ],
)
def test_view_on_a_host_it_cannot_bind_exits_2_at_once(host, needle):
    """`view --host` that cannot be bound: one line, exit 2, and no server left waiting."""
    done = subprocess.run(
        [sys.executable, "-m", "flyswatter.cli", "view", "--host", host],
        capture_output=True,
        text=True,
        timeout=120,  # a server waiting on it never ends
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and host in lines[0], done.stderr


@pytest.mark.parametrize(
    ("outputs", "needle"),
    [
        (
            ["--record", "r.npz", "--html", "r.npz"],
            "--record r.npz and --html r.npz both write r.npz",
        ),
        (["--html", "v.html", "--viser", "v.html"], "--html v.html and --viser v.html both write"),
        (["--urscript", "u.script", "--html", "u.csv"], "--urscript u.script both write u.csv"),
        (["--record", "b.mcap", "--html", "b"], "--record b.mcap and --html b both write b"),
    ],
)
def test_two_outputs_naming_one_file_are_refused_before_planning(tmp_path, outputs, needle):
    """Outputs that would overwrite each other (a URScript's table beside it, a bag's folder
    included): exit 2, one line naming both, and nothing written."""
    done = subprocess.run(
        [sys.executable, "-m", "flyswatter.cli", "swat", "--mode", "seed", *DEMO, *outputs],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert needle in lines[0] and lines[0].endswith("give each output its own file")
    assert done.stdout == "" and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option", ["--record", "--html", "--viser", "--urscript"])
def test_an_output_that_is_a_folder_is_refused_before_planning(tmp_path, option, capsys):
    """swat writing a file onto an existing folder: one line, exit 2, before any episode."""
    folder = tmp_path / "out.npz"
    folder.mkdir()
    assert main(["swat", "--mode", "seed", *DEMO, option, str(folder)]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip().splitlines() == [
        f"flyswatter: error: {option} {folder} is a folder; give a file name"
    ]
    assert captured.out == "" and list(folder.iterdir()) == []


def test_a_terminated_table_exits_143_with_one_line(tmp_path, capsys, monkeypatch):
    """A SIGTERM (raised as Terminated where it arrives) stops `table`: exit 143, one
    line saying the CSV was not written, and no CSV."""
    from flyswatter.cli.parser import Terminated
    from flyswatter.evaluation import table

    def terminated(*args, **kwargs):
        raise Terminated

    monkeypatch.setattr(table, "report_table", terminated)
    path = tmp_path / "t.csv"
    assert main(["table", "--csv", str(path), "--quiet"]) == 143
    assert capsys.readouterr().err.splitlines() == [f"flyswatter: terminated: {path} not written"]
    assert not path.exists()


STOPS = [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")]


@pytest.mark.parametrize(("signum", "status", "word"), STOPS, ids=["SIGINT", "SIGTERM"])
def test_a_bag_stopped_while_written_keeps_the_earlier_bag_and_says_so(
    tmp_path, capsys, signum, status, word
):
    """A signal while the bag is written: its exit status, one line naming the bag not
    written, the earlier bag byte for byte, and nothing else beside it."""
    pytest.importorskip("rosbags.rosbag2")
    record = tmp_path / "r.mcap"
    assert main(["swat", *DEMO, "--record", str(record)]) == 0
    capsys.readouterr()
    earlier = {p.name: p.read_bytes() for p in (tmp_path / "r").iterdir()}
    process = subprocess.Popen(
        [sys.executable, "-m", "flyswatter.cli", "swat", *DEMO, "--record", str(record),
         "--inline-meshes"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while process.poll() is None and time.monotonic() < deadline:
        if list(tmp_path.glob(".r.*.part/r/r.mcap")):  # the new bag's messages are going in
            break
        time.sleep(0.005)
    assert process.poll() is None, "the bag was written before the signal could be sent"
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == status
    assert stderr.strip().splitlines() == [
        f"flyswatter: {word}: not written: {record} (any earlier file of that name is left "
        "as it was)"
    ]
    assert [p.name for p in tmp_path.iterdir()] == ["r"]
    assert {p.name: p.read_bytes() for p in (tmp_path / "r").iterdir()} == earlier
