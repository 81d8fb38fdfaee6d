"""Every citation of the design documents (`docs/model.md 2.6`, `docs/interfaces.md 3`, ...) names a
file under docs/ and a section that file has (scripts/check_doc_refs.py; docs/README.md).

Every file is converted (issue 14): ALLOW_OLD lists paths where an old form would only warn, and
is empty.
"""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
ALLOW_OLD: list = []

spec = importlib.util.spec_from_file_location("check_doc_refs", ROOT / "scripts" / "check_doc_refs.py")
check_doc_refs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_doc_refs)


def test_every_citation_resolves(capsys):
    rc = check_doc_refs.main(ALLOW_OLD)
    out = capsys.readouterr().out
    errors = [line for line in out.splitlines() if ": error: " in line]
    assert rc == 0 and not errors, "\n".join(errors)


def test_the_checker_finds_a_missing_section_and_rewrites_an_old_form(tmp_path, monkeypatch):
    # A scratch tree with one design document and one file citing it, old and new forms mixed.
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "model.md").write_text("# Model\n\n## 2.6 Cavity\n\n| V13 | x |\n")
    src = tmp_path / "a.rs"
    old = "hssv" + "-model"  # split so that this file itself holds no old-form citation
    src.write_text(f"// see {old} 2.6 and {old}\n// V13, docs/model.md 2.7\n")
    monkeypatch.setattr(check_doc_refs, "ROOT", tmp_path)
    monkeypatch.setattr(check_doc_refs, "_sections_cache", {})
    assert check_doc_refs.main([str(src)]) == 1  # two old forms, one missing section
    assert check_doc_refs.main(["--fix", str(src)]) == 1  # the missing section remains
    assert src.read_text() == "// see docs/model.md 2.6 and docs/model.md\n// V13, docs/model.md 2.7\n"
    src.write_text("// docs/model.md 2.6, V13\n")
    assert check_doc_refs.main([str(src)]) == 0
