"""Kernel moments: normalisation, exact linear gradients on a lattice, compact support, shape."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from sph.kernels import KERNELS

NAMES = sorted(KERNELS)


@pytest.mark.parametrize("name", NAMES)
def test_integral_is_one(name):
    k = KERNELS[name]
    # 2D: int W dA = norm2d int_0^2 w(q) 2 pi q dq
    val, _ = integrate.quad(lambda q: k.w(q) * 2 * math.pi * q, 0, 2, points=[1.0])
    assert k.norm2d * val == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("name", NAMES)
def test_shape_and_compact_support(name):
    k = KERNELS[name]
    q = np.linspace(0, 2.5, 2001)
    w = np.array([k.w(v) for v in q])
    fq = np.array([k.fq(v) for v in q[1:]])
    assert (w >= 0).all() and (w[q >= 2.0] == 0).all()
    assert (np.diff(w) <= 1e-15).all()          # monotone: dW/dr <= 0
    assert (fq <= 0).all() and (fq[q[1:] >= 2.0] == 0).all()
    # fq = w'/q against a finite difference
    qq = np.linspace(0.1, 1.9, 19)
    fd = np.array([(k.w(v + 1e-6) - k.w(v - 1e-6)) / 2e-6 / v for v in qq])
    assert np.allclose([k.fq(v) for v in qq], fd, atol=1e-6)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("h_over_dx", [1.3, 1.5])
def test_lattice_sums(name, h_over_dx):
    """On a square lattice: sum V W = 1 to 2 % (1.05 % at worst, Wendland at h = 1.3 dx), and the SPH gradient of a linear field f = a.x,
    sum V f_j grad_i W_ij, points exactly along a (lattice symmetry: to 1e-12) with a magnitude
    within 3 % of |a| (the lattice quadrature of the kernel's second moment: 2.6 % at worst,
    Wendland C2 at h = 1.3 dx)."""
    k = KERNELS[name]
    dx = 0.01
    h = h_over_dx * dx
    n = int(math.ceil(2 * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    xj, yj = i.ravel() * dx, j.ravel() * dx
    r = np.hypot(xj, yj)
    q = r / h
    w = np.array([k.w(v) for v in q]) * k.norm2d / h**2
    V = dx * dx
    assert np.sum(V * w) == pytest.approx(1.0, abs=0.02)
    f = np.array([k.fq(v) for v in q]) * k.norm2d / h**4      # grad_i W_ij = f x_ij, x_ij = -x_j
    a = np.array([0.7, -1.3])
    fj = a[0] * xj + a[1] * yj
    grad = np.array([np.sum(V * fj * f * (-xj)), np.sum(V * fj * f * (-yj))])
    ratio = grad / a
    assert ratio[0] == pytest.approx(ratio[1], rel=1e-12)
    assert ratio[0] == pytest.approx(1.0, abs=0.03)
