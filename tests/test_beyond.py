"""results.md's section on the studies beyond the paper's rooms reads their numbers from the files they leave."""

import json

from vnav.study.beyond import FILES, section


def test_without_the_studies_results_the_section_names_their_commands_only(tmp_path):
    text = "\n".join(section(tmp_path))
    for command in ("vnav study --rooms N --docs docs", "vnav tune --docs docs", "vnav gainset --docs docs"):
        assert command in text
    assert "|" not in text


def test_the_section_gives_each_studys_numbers_from_its_file(tmp_path):
    rooms = {"command": "vnav study --rooms 4", "count": 4, "controls": {"continuous": {"strategies": {
        st: {"runs": 4, "arrived": k, "rate": k / 4, "interval": [0.1, 0.9],
             "outcomes": {"arrived": k, "collision": 4 - k}} for st, k in (("convex", 3), ("dynamical", 1))}}}}
    tune = {"command": "vnav tune", "samples": 3, "rooms": 2, "test_rooms": 5,
            "test": [{"runs": 10, "arrived": 9, "rate": 0.9, "interval": [0.6, 0.98]},
                     {"runs": 10, "arrived": 7, "rate": 0.7, "interval": [0.4, 0.89]}]}
    gainset = {"command": "vnav gainset", "judged": 6, "claims": 13, "most": 5, "all_hold": 0, "never": ["a", "b"]}
    for name, data in (("rooms", rooms), ("tune", tune), ("gainset", gainset)):
        (tmp_path / FILES[name]).write_text(json.dumps(data))
    lines = section(tmp_path)
    assert not any("outside every envelope" in line for line in lines)   # that study's file is not there
    (tmp_path / "rooms_outside").mkdir()
    (tmp_path / FILES["outside"]).write_text(json.dumps({**rooms, "command": "vnav study --rooms 4 --clear 150"}))
    again = section(tmp_path)
    assert sum("| continuous | convex | 4 | 3 | 75.0 %" in line for line in again) == 2
    assert any(line.startswith("**Rooms that start outside every envelope** (`vnav study --rooms 4 --clear 150`")
               for line in again)
    assert not any("tuned under the hold" in line for line in again)
    (tmp_path / "rooms_tuned").mkdir()
    (tmp_path / FILES["tuned"]).write_text(json.dumps({**rooms, "params": {"beta_ca": 0.03}}))
    tuned = section(tmp_path)
    assert sum("| continuous | convex | 4 | 3 | 75.0 %" in line for line in tuned) == 3
    assert any(line.startswith("**The same rooms with gains tuned under the hold**") and "beta_ca = 0.03" in line
               for line in tuned)
    assert "| continuous | convex | 4 | 3 | 75.0 % | 10.0–90.0 % | 1 | 0 | 0 | 0 |" in lines
    assert "| continuous | dynamical | 4 | 1 | 25.0 % | 10.0–90.0 % | 3 | 0 | 0 | 0 |" in lines
    assert "| chosen | 10 | 9 | 90.0 % (60.0–98.0 %) |" in lines and "| defaults | 10 | 7 | 70.0 % (40.0–89.0 %) |" in lines
    # the lowest rate of the table, named with its strategy and control (dynamical: 1 of 4)
    assert "The least success rate of the table: 25.0 % (10.0–90.0 %), dynamical under continuous control." in lines
    text = "\n".join(lines)
    assert "6 settings, each judged on the 13 claims" in text and "the most any gives is 5, and 2 hold in none" in text


def test_a_study_with_no_run_yet_names_no_least_rate():
    from vnav.study.beyond import least_rate
    empty = {"controls": {"continuous": {"strategies": {
        st: {"runs": 0, "arrived": 0, "rate": 0.0, "interval": [0.0, 1.0], "outcomes": {}}
        for st in ("convex", "dynamical")}}}}
    assert least_rate(empty) == "No run of the study has a result yet."
