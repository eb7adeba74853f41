"""`python -m shaketable.robustness --report`: the table goes into a paper report.md as its own section.

The table itself takes minutes (8 plant errors × calibrate + 6 paper runs); docs/compensators.md gives it.
Here: the section is appended once, replaced (not duplicated) on a rerun, and the sections after it stay.
"""

from shaketable.robustness import SECTION, into_report

REPORT = "# Report\n\n## Settings\n\nx\n\n## Figures\n\n![f](f.png)\n"


def test_the_table_is_appended_then_replaced_in_place():
    once = into_report(REPORT, "| a |\n|---|\n| 1 |\n")
    assert once.startswith(REPORT.rstrip("\n")) and once.count(SECTION) == 1 and once.endswith("| 1 |\n")
    middle = once.replace(SECTION, "## Robustness to plant errors") + "\n## After\n\nkept\n"
    twice = into_report(middle, "| a |\n|---|\n| 2 |\n")
    assert twice.count(SECTION) == 1 and "| 2 |" in twice and "| 1 |" not in twice
    assert twice.endswith("## After\n\nkept\n") and "## Figures" in twice
