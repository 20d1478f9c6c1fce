"""The paper's filter with its gradient computed as the paper prints it: grad f = J^T e.

Same mathematics as :class:`fusion.PaperFilter`, written the way firmware transcribed from
eq. (17)-(22) computes it: the six residuals e = (e_a, e_m), the full 6 x 4 Jacobian J of the
predicted readings with respect to q, entry by entry, and the product J^T e, with no shared
subexpressions. Its results equal PaperFilter's to rounding; its operation count is larger,
which is what a cost model counting this code sees (docs/timing-model.md).
"""

from __future__ import annotations

from typing import Any

from fusion.paper_filter import PaperFilter


class PaperFilterAsPrinted(PaperFilter):
    """:class:`PaperFilter` evaluating grad f = J^T e term by term (eq. 21-22 as printed)."""

    def _correction(self, q0: Any, q1: Any, q2: Any, q3: Any,
                    ref: tuple[Any, ...] | None) -> tuple[Any, Any, Any, Any]:
        c, s, beta, two, one, zero = self._kc
        if ref is None:
            return zero, zero, zero, zero
        ax, ay, az, mx, my, mz, mag_ok = ref
        four = two + two
        # (17) predicted gravity in the paper's convention: a~ = -(T31, T32, T33)
        t31 = two * (q1 * q3 - q0 * q2)
        t32 = two * (q2 * q3 + q0 * q1)
        t33 = one - two * (q1 * q1 + q2 * q2)
        # (19) predicted field: m~ = c (T21, T22, T23) - s (T31, T32, T33)
        t21 = two * (q1 * q2 + q0 * q3)
        t22 = one - two * (q1 * q1 + q3 * q3)
        t23 = two * (q2 * q3 - q0 * q1)
        # (18), (20): e = measured - predicted
        e0, e1, e2 = ax + t31, ay + t32, az + t33
        if mag_ok:
            e3 = mx - (c * t21 - s * t31)
            e4 = my - (c * t22 - s * t32)
            e5 = mz - (c * t23 - s * t33)
        else:
            e3 = e4 = e5 = zero
        # J = de/dq, row by row: d(T3k)/dq for e_a, s d(T3k)/dq - c d(T2k)/dq for e_m
        a0, a1, a2, a3 = -two * q2, two * q3, -two * q0, two * q1  # d(T31)/dq
        b0, b1, b2, b3 = two * q1, two * q0, two * q3, two * q2  # d(T32)/dq
        d0, d1, d2, d3 = zero, -four * q1, -four * q2, zero  # d(T33)/dq
        u0, u1, u2, u3 = two * q3, two * q2, two * q1, two * q0  # d(T21)/dq
        v0, v1, v2, v3 = zero, -four * q1, zero, -four * q3  # d(T22)/dq
        w0, w1, w2, w3 = -two * q1, -two * q0, two * q3, two * q2  # d(T23)/dq
        x0, x1, x2, x3 = s * a0 - c * u0, s * a1 - c * u1, s * a2 - c * u2, s * a3 - c * u3
        y0, y1, y2, y3 = s * b0 - c * v0, s * b1 - c * v1, s * b2 - c * v2, s * b3 - c * v3
        z0, z1, z2, z3 = s * d0 - c * w0, s * d1 - c * w1, s * d2 - c * w2, s * d3 - c * w3
        # grad f = J^T e (eq. 22): each component summed over the six rows in order
        g0 = zero + a0 * e0 + b0 * e1 + d0 * e2 + x0 * e3 + y0 * e4 + z0 * e5
        g1 = zero + a1 * e0 + b1 * e1 + d1 * e2 + x1 * e3 + y1 * e4 + z1 * e5
        g2 = zero + a2 * e0 + b2 * e1 + d2 * e2 + x2 * e3 + y2 * e4 + z2 * e5
        g3 = zero + a3 * e0 + b3 * e1 + d3 * e2 + x3 * e3 + y3 * e4 + z3 * e5
        n2 = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3
        if n2 > zero:
            r = beta * self._inv_sqrt(n2)  # (23): beta grad f / |grad f|
            return g0 * r, g1 * r, g2 * r, g3 * r
        return zero, zero, zero, zero
