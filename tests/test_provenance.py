"""postproc.provenance: the commit and command line a result table records."""
import re

from postproc.provenance import ROOT, command_line, head_commit


def test_the_commit_is_the_checkouts_and_empty_outside_git(tmp_path):
    c = head_commit()
    if (ROOT / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{7,40}", c)
    assert head_commit(tmp_path) == ""


def test_the_command_line_quotes_its_arguments():
    assert command_line("benchmarks/x.py", ["out/a b", "--k", 3]) == "python benchmarks/x.py 'out/a b' --k 3"


def test_the_provenance_line_names_commit_and_command():
    from postproc.provenance import made_by

    line = made_by("benchmarks/x.py", ["a"])
    assert line.startswith("commit ") and line.endswith("; `python benchmarks/x.py a`")
