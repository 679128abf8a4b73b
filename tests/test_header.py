"""The C header documents every public function as ERFA's do: a block before it that says what it is given,
returns and what status it gives (at least one of Returned: and Status:)."""

import re
from pathlib import Path

HEADER = Path(__file__).resolve().parents[1] / "core" / "include" / "starsieve.h"


def test_every_public_function_has_its_block():
    text = HEADER.read_text()
    protos = list(re.finditer(r"\n(?:int|int64_t|void|uint32_t|double|ss_camera|const char \*)\s*\**\s*(ss_\w+)\([^;]*\);", text))
    assert len(protos) >= 40
    bare = []
    for m in protos:
        before = text[:m.start()]
        block = before[before.rfind("/*"):] if before.rfind("*/") > before.rfind(";") else ""
        if "Returned:" not in block and "Status:" not in block:
            bare.append(m.group(1))
    assert bare == []
