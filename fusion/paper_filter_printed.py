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
        e = [ax + t31, ay + t32, az + t33]
        if mag_ok:
            e += [mx - (c * t21 - s * t31), my - (c * t22 - s * t32), mz - (c * t23 - s * t33)]
        else:
            e += [zero, zero, zero]
        # J = de/dq, row by row: d(T3k)/dq for e_a, -c d(T2k)/dq + s d(T3k)/dq for e_m
        d31 = (-two * q2, two * q3, -two * q0, two * q1)
        d32 = (two * q1, two * q0, two * q3, two * q2)
        d33 = (zero, -four * q1, -four * q2, zero)
        d21 = (two * q3, two * q2, two * q1, two * q0)
        d22 = (zero, -four * q1, zero, -four * q3)
        d23 = (-two * q1, -two * q0, two * q3, two * q2)
        jacobian = [d31, d32, d33,
                    [s * d31[i] - c * d21[i] for i in range(4)],
                    [s * d32[i] - c * d22[i] for i in range(4)],
                    [s * d33[i] - c * d23[i] for i in range(4)]]
        # grad f = J^T e (eq. 22)
        g = [zero, zero, zero, zero]
        for k in range(6):
            row = jacobian[k]
            ek = e[k]
            for i in range(4):
                g[i] = g[i] + row[i] * ek
        n2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2] + g[3] * g[3]
        if n2 > zero:
            r = beta * self._inv_sqrt(n2)  # (23): beta grad f / |grad f|
            return g[0] * r, g[1] * r, g[2] * r, g[3] * r
        return zero, zero, zero, zero
