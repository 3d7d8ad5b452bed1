"""The planted regressions still apply: each one's original text occurs exactly once in its file.

(``make planted`` plants them and runs the suite, minutes; this check is instant, so that an edit
that moves a regression's text fails here first rather than in CI's last step.)
"""

from __future__ import annotations

import pytest

from tests.mutation.planted import REGRESSIONS, ROOT


@pytest.mark.parametrize("reg", REGRESSIONS, ids=[r.name for r in REGRESSIONS])
def test_each_planted_regression_finds_its_text_once(reg):
    found = (ROOT / reg.path).read_text().count(reg.old)
    assert found == 1, f"{reg.name}: found {found} times; update its text in tests/mutation/planted.py"
    assert reg.old != reg.new
