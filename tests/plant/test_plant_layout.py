"""One layout description (softgrip.plant.layout) for every kernel that indexes the plant's arrays."""
from pathlib import Path

import pytest

from softgrip.plant import Plant
from softgrip.plant import layout as L

PLANT = Path(L.__file__).parent
KERNELS = [PLANT / "kernel.c", PLANT.parent / "diagnosis" / "synth" / "truth_kernel.c"]


def test_generated_header_is_current():
    assert L.HEADER.read_text() == L.c_header(), "run `python -m softgrip.plant.layout` to regenerate plant_layout.h"


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda p: p.name)
def test_kernel_agrees_with_the_description(kernel):
    text = kernel.read_text()
    assert L.check_c_source(text, kernel.name) == []
    assert '#include "pneumatics.h"' in text or '#include "plant_layout.h"' in text


def test_a_disagreeing_kernel_is_caught():
    stale = "enum { C_SUP, B_SUP, C_VENT, B_VENT, NP };\nenum { S_M, S_TH, S_P, S_OM, S_VS_ACT, S_VS_CMD, S_VS_T,\n" \
            " S_VE_ACT, S_VE_CMD, S_VE_T, S_PLAG, S_DP, S_TR, NS };"
    problems = L.check_c_source(stale, "stale.c")
    assert len(problems) == 2 and "missing" in problems[0] and "(order)" in problems[1]


def test_python_names_and_array_shapes_follow_the_description():
    size, names = L.GROUPS["channel parameters (rows of P)"]
    assert [getattr(L, n) for n, _ in names] == list(range(len(names))) and L.NP == len(names)
    plant = Plant()
    assert plant.P.shape[1] == L.NP and plant.GP.shape == (L.NGP,) and plant.S.shape[1] == L.NS
    assert plant.GS.shape == (L.NGS,)
