"""The CasADi-generated regressor C: self-contained, up to date, and equal to the closed form."""
import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from tests.support.checks import rel_err

from fmus import codegen
from controllers.description.rigid_body import regressor

CC = shutil.which("cc") or shutil.which("gcc")


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    assert CC, "a C compiler is required"
    lib = tmp_path_factory.mktemp("regressor") / "libvdc_regressor.so"
    src = codegen.OUT_DIR / "vdc_regressor.c"
    (lib.parent / "precision.h").write_text("")  # the double build's: vdc_real is double
    subprocess.run([CC, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Werror", "-Wno-unused-parameter",
                    f"-I{lib.parent}", f"-I{codegen.OUT_DIR.parent / 'common'}", "-o", str(lib), str(src), "-lm"],
                   check=True)
    return ctypes.CDLL(str(lib))


def test_checked_in_code_is_what_generation_produces():
    assert codegen.differs_from_checked_in() == [], "run 'vdcsim codegen' and commit fmus/generated"


def test_generated_code_needs_no_casadi_headers():
    """<math.h>, and the regressor.c our fmu_types.h for vdc_real (its arithmetic, double or float)."""
    for name in codegen.FILES:
        includes = [ln for ln in (codegen.OUT_DIR / name).read_text().splitlines() if ln.startswith("#include")]
        assert includes in ([], ['#include <math.h>', '#include "fmu_types.h"']), includes


def call(lib, dVr, Vr, omega, g):
    f = lib.vdc_regressor
    ll = ctypes.c_longlong
    sz = [ll() for _ in range(4)]
    assert lib.vdc_regressor_work(*(ctypes.byref(s) for s in sz)) == 0
    sz_arg, sz_res, sz_iw, sz_w = (s.value for s in sz)
    inputs = [np.ascontiguousarray(x, dtype=float) for x in (dVr, Vr, omega, g)]
    out = np.zeros(78)
    arg = (ctypes.POINTER(ctypes.c_double) * max(sz_arg, 4))(*[x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for x in inputs])
    res = (ctypes.POINTER(ctypes.c_double) * max(sz_res, 1))(out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    iw = (ll * max(sz_iw, 1))()
    w = (ctypes.c_double * max(sz_w, 1))()
    assert f(arg, res, iw, w, 0) == 0
    return out.reshape(13, 6).T  # CasADi writes dense matrices column by column


def test_generated_c_equals_closed_form(compiled, rng):
    for _ in range(500):
        dVr, Vr, omega, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3) * 9.8
        assert rel_err(call(compiled, dVr, Vr, omega, g), regressor(dVr, Vr, omega, g)) <= 1e-12


def test_casadi_function_equals_closed_form(rng):
    f = codegen.build()
    dVr, Vr, omega, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    assert rel_err(np.array(f(dVr, Vr, omega, g)), regressor(dVr, Vr, omega, g)) <= 1e-12
