"""Larger instances of the development set's colored models: the color class a
``-COL-`` model enumerates (``<cyclicenumeration>``) rewritten with N constants, the
ids and names following the model's own (``pId1`` ... ``pIdN``, or ``process0`` ...).
The contest's ``-PT-`` instance of the same family and size is this model's unfolding.

    python benchmarks/scaled_models.py ../shared/mcc/dev/SharedMemory-COL-000005 20 OUT_DIR
"""

from __future__ import annotations

import pathlib
import re
import sys


def scaled(model: pathlib.Path, n: int) -> str:
    """The model's PNML text with its one enumerated color class made ``n`` long."""
    text = (model / "model.pnml").read_text()
    found = re.search(r"(<cyclicenumeration>\s*)(.*?)(\s*</cyclicenumeration>)", text, re.DOTALL)
    if found is None or text.count("<cyclicenumeration>") != 1:
        raise ValueError(f"{model}: not one enumerated color class")
    constants = re.findall(r'<feconstant id="([^"]*?)(\d+)" name="([^"]*?)(\d+)"/>',
                           found.group(2))
    prefix, first, name_prefix = constants[0][0], int(constants[0][1]), constants[0][2]
    indent = re.search(r"\n(\s*)<feconstant", found.group(0))
    pad = indent.group(1) if indent else ""
    body = f"\n{pad}".join(f'<feconstant id="{prefix}{k}" name="{name_prefix}{k}"/>'
                            for k in range(first, first + n))
    return text[:found.start(2)] + body + text[found.end(2):]


def main(model: str, n: int, out: str) -> None:
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "model.pnml").write_text(scaled(pathlib.Path(model), n))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3])
