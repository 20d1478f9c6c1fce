"""docs/timing-model.md shows what the models compute now: its tables are the generated ones."""

from pathlib import Path

import pytest

from hil import audit

DOC = Path(__file__).resolve().parents[2] / "docs" / "timing-model.md"


@pytest.fixture(scope="module")
def generated():
    return audit.generated_tables(audit.tables())


def test_the_doc_has_every_generated_table(generated):
    assert set(audit.generated_tables(DOC.read_text(encoding="utf-8"))) == set(generated)


def test_every_table_of_the_doc_matches_the_models(generated):
    documented = audit.generated_tables(DOC.read_text(encoding="utf-8"))
    stale = [name for name, table in generated.items() if documented.get(name) != table]
    assert not stale, (f"tables {stale} of {DOC.name} are out of date: run "
                       "`python -m hil.audit --update docs/timing-model.md`")


def test_updating_a_doc_replaces_only_the_tables():
    text = ("intro\n\n<!-- table:a -->\n| old |\n| --- |\n\nafter a\n<!-- table:b -->\n| b |\n"
            "text\n")
    new = "<!-- table:a -->\n| new |\n| --- |\n| row |\n\n<!-- table:c -->\n| c |"
    assert audit.update_doc(text, new) == ("intro\n\n<!-- table:a -->\n| new |\n| --- |\n"
                                           "| row |\n\nafter a\n<!-- table:b -->\n| b |\n"
                                           "text\n")
