"""The folded kernels: per-joint C bodies with each joint's constants folded, the tree recursion unrolled over them.

``folded_source(robot, functions)`` writes ``<m>_folded.c`` and ``.h``: M (CRBA), h and g (RNEA), each
point's J and J' q', and the kernels combining them, each one C function behind CasADi's calling
convention (drm_model.h's drm_eval_fn and drm_work_fn), as codegen/emit.py's "folded" mode lists
them (``folded_functions``). The recursions are runtime/tree.c's (world-aligned spatial algebra,
the same table, codegen/tree.py's ``tree_arrays``, frames turned onto general axes), written out
joint by joint with that joint's constants in place: a rotation about a known axis is two columns
turned by one sine and one cosine, a fixed placement's or an inertia's zero entries drop out of every
product (and ones multiply nothing), a massless link adds nothing, the inertias are symmetric (six
entries, not nine), and a single point's kernels take the joints on its path only. Each joint's
body is a bounded number of lines, and CRBA writes one line per (joint, ancestor) pair, so the C
grows as nv times the tree's depth, never as a trace of the whole M (CasADi's straight-line code).
numpy only: nothing is traced. No timestamps or paths: the bytes are a function of the description.
"""
from __future__ import annotations

import re

from .robot import Robot
from .tree import _c_header, tree_arrays

# a value in the emitted code: a Python float (a constant, folded) or a C expression that is an
# identifier or an indexed input (q[3])
Val = object
_NAME = re.compile(r"\bt[0-9]+\b")


def _is_const(v) -> bool:
    return isinstance(v, float)


class _Body:
    """The statements of one C function, with constant folding: every arithmetic helper returns a
    float when its result is a constant and otherwise the name of a new const local."""

    def __init__(self):
        self.lines: list[str] = []
        self.n = 0

    def new(self, expr: str) -> str:
        name = f"t{self.n}"
        self.n += 1
        self.lines.append((name, expr))
        return name

    def live(self, outputs) -> list[str]:
        """the statements the outputs need, in order (a local nothing reads is not written: no
        unused variables, and a kernel emits only its own part of the shared kinematics)"""
        need = {v for v in outputs if not _is_const(v)}
        keep = []
        for name, expr in reversed(self.lines):
            if name in need:
                keep.append(f"  const double {name} = {expr};")
                need.update(_NAME.findall(expr))
        return keep[::-1]

    def sum(self, terms, const: float = 0.0):
        """sum over terms of the product of each term's factors (floats and names), plus const"""
        c0 = float(const)
        parts: list[tuple[float, list[str]]] = []
        for factors in terms:
            coef, names = 1.0, []
            for f in factors:
                if _is_const(f):
                    coef *= f
                else:
                    names.append(f)
            if coef == 0.0:
                continue
            if not names:
                c0 += coef
                continue
            parts.append((coef, names))
        if not parts:
            return c0
        if c0 == 0.0 and len(parts) == 1 and parts[0][0] == 1.0 and len(parts[0][1]) == 1:
            return parts[0][1][0]
        expr = ""
        for coef, names in parts:
            prod = " * ".join(names)
            if coef == 1.0:
                sign, body = "+", prod
            elif coef == -1.0:
                sign, body = "-", prod
            elif coef < 0:
                sign, body = "-", f"{-coef!r} * {prod}"
            else:
                sign, body = "+", f"{coef!r} * {prod}"
            expr = (("-" if sign == "-" else "") + body) if not expr else f"{expr} {sign} {body}"
        if c0 != 0.0:
            expr += f" + {c0!r}" if c0 > 0 else f" - {-c0!r}"
        return self.new(expr)

    def add(self, *xs):
        return self.sum([(x,) for x in xs])

    def mul(self, a, b):
        return self.sum([(a, b)])


def _cross(e: _Body, a, b) -> list:
    return [e.sum([(a[1], b[2]), (-1.0, a[2], b[1])]), e.sum([(a[2], b[0]), (-1.0, a[0], b[2])]),
            e.sum([(a[0], b[1]), (-1.0, a[1], b[0])])]


def _dot(e: _Body, a, b):
    return e.sum([(x, y) for x, y in zip(a, b)])


def _mat_vec(e: _Body, A, x) -> list:
    """A (9, column-major) times x (3)"""
    return [e.sum([(A[r + 3 * k], x[k]) for k in range(3)]) for r in range(3)]


class _Tree:
    """One function's view of the robot: the tree table, and the per-joint quantities emitted on
    first use (a joint's kinematics pulls its parent's first), so that a kernel emits only what it
    needs."""

    def __init__(self, t, e: _Body):
        self.t, self.e = t, e
        self.R, self.p, self.S, self.body, self.V, self.A = {}, {}, {}, {}, {}, {}
        c = t.coupling
        self.q, self._qd, self.qd = {}, {}, {}
        for j in range(t.nv):
            src, mult, off = (j, 1.0, 0.0) if c is None else (int(c.source[j]), float(c.multiplier[j]),
                                                               float(c.offset[j]))
            self.q[j] = e.sum([(mult, f"q[{src}]")], off)
            self._qd[j] = (mult, f"qd[{src}]")

    def qdot(self, j: int):
        """tree joint j's velocity (emitted on first use: only the kernels that take qd read it)"""
        if j not in self.qd:
            self.qd[j] = self.e.sum([self._qd[j]])
        return self.qd[j]

    def kin(self, i: int) -> None:
        """joint i's link rotation R (9, column-major), origin p and motion subspace S = (z, p x z)"""
        if i in self.R:
            return
        t, e = self.t, self.e
        par = int(t.parent[i])
        if par >= 0:
            self.kin(par)
            Rp, pp = self.R[par], self.p[par]
        else:
            Rp, pp = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0]
        xyz = [float(x) for x in t.xyz[i]]
        p = [e.sum([(Rp[r + 3 * k], xyz[k]) for k in range(3)] + [(pp[r],)]) for r in range(3)]
        rot = [float(x) for x in t.rot[i]]
        if t.placed[i]:
            Rj = [e.sum([(Rp[r + 3 * k], rot[k + 3 * c]) for k in range(3)]) for c in range(3) for r in range(3)]
        else:
            Rj = list(Rp)
        kind = int(t.kind[i])
        if kind == 7:  # prismatic: a translation along the constant axis
            axis = [float(x) for x in t.axis[i]]
            R = Rj
            z = _mat_vec(e, Rj, axis)
            p = [e.sum([(p[r],), (z[r], self.q[i])]) for r in range(3)]
            S = [0.0, 0.0, 0.0, *z]
        else:  # about +-e_w: columns u, v of Rj turn in their plane, column w is the axis
            w = kind % 3
            u, v = (w + 1) % 3, (w + 2) % 3
            sign = 1.0 if kind < 3 else -1.0
            s, c = e.new(f"sin({self.q[i]})"), e.new(f"cos({self.q[i]})")
            R = [0.0] * 9
            for r in range(3):
                ju, jv, jw = Rj[r + 3 * u], Rj[r + 3 * v], Rj[r + 3 * w]
                R[r + 3 * u] = e.sum([(c, ju), (sign, s, jv)])
                R[r + 3 * v] = e.sum([(c, jv), (-sign, s, ju)])
                R[r + 3 * w] = jw
            z = [jw if sign > 0 else e.sum([(-1.0, jw)]) for jw in Rj[3 * w:3 * w + 3]]
            S = [*z, *_cross(e, p, z)]
        self.R[i], self.p[i], self.S[i] = R, p, S

    def inertia(self, i: int) -> list:
        """link i's inertia at the world origin: m, h = m c (3), I_O (xx yy zz xy xz yz)"""
        if i in self.body:
            return self.body[i]
        self.kin(i)
        t, e = self.t, self.e
        R, p = self.R[i], self.p[i]
        m = float(t.mass[i])
        Ic = [float(x) for x in t.inertia[i]]
        cl = [float(x) for x in t.com[i]]
        c = [e.sum([(R[r + 3 * k], cl[k]) for k in range(3)] + [(p[r],)]) for r in range(3)]
        cols = ([Ic[0], Ic[3], Ic[4]], [Ic[3], Ic[1], Ic[5]], [Ic[4], Ic[5], Ic[2]])
        A = [_mat_vec(e, R, col) for col in cols]  # R Ic, by column

        def art(r, s):  # (R Ic R')(r, s)
            return [(A[k][r], R[s + 3 * k]) for k in range(3)]

        b = [m, e.mul(m, c[0]), e.mul(m, c[1]), e.mul(m, c[2]),
             e.sum(art(0, 0) + [(m, c[1], c[1]), (m, c[2], c[2])]),
             e.sum(art(1, 1) + [(m, c[0], c[0]), (m, c[2], c[2])]),
             e.sum(art(2, 2) + [(m, c[0], c[0]), (m, c[1], c[1])]),
             e.sum(art(0, 1) + [(-m, c[0], c[1])]),
             e.sum(art(0, 2) + [(-m, c[0], c[2])]),
             e.sum(art(1, 2) + [(-m, c[1], c[2])])]
        self.body[i] = b
        return b

    def moments(self, i: int) -> list:
        """link i's m and m c alone (what g needs)"""
        if i in self.body:
            return self.body[i][:4]
        self.kin(i)
        t, e = self.t, self.e
        R, p = self.R[i], self.p[i]
        m = float(t.mass[i])
        cl = [float(x) for x in t.com[i]]
        c = [e.sum([(R[r + 3 * k], cl[k]) for k in range(3)] + [(p[r],)]) for r in range(3)]
        return [m, e.mul(m, c[0]), e.mul(m, c[1]), e.mul(m, c[2])]

    def velocity(self, i: int) -> None:
        """link i's spatial velocity V and its acceleration at q'' = 0 (runtime/tree.c's velocity_step)"""
        if i in self.A:
            return
        self.kin(i)
        e, S = self.e, self.S[i]
        qd = self.qdot(i)
        par = int(self.t.parent[i])
        if par < 0:
            self.V[i] = [e.mul(S[k], qd) for k in range(6)]
            self.A[i] = [0.0] * 6
            return
        self.velocity(par)
        Vp, Ap = self.V[par], self.A[par]
        a = _cross(e, Vp[:3], S[:3])
        b = _cross(e, Vp[:3], S[3:])
        c = _cross(e, Vp[3:], S[:3])
        self.V[i] = [e.sum([(Vp[k],), (S[k], qd)]) for k in range(6)]
        self.A[i] = ([e.sum([(Ap[r],), (a[r], qd)]) for r in range(3)] +
                     [e.sum([(Ap[3 + r],), (b[r], qd), (c[r], qd)]) for r in range(3)])


def _apply(e: _Body, b, w, v) -> list:
    """(n, f) = the inertia b applied to the motion (w, v): n = I_O w + h x v, f = m v - h x w"""
    h, I = b[1:4], b[4:]
    hv, hw = _cross(e, h, v), _cross(e, h, w)
    rows = ((I[0], I[3], I[4]), (I[3], I[1], I[5]), (I[4], I[5], I[2]))
    n = [e.sum([(rows[r][k], w[k]) for k in range(3)] + [(hv[r],)]) for r in range(3)]
    f = [e.sum([(b[0], v[r]), (-1.0, hw[r])]) for r in range(3)]
    return n + f


def _crba(tr: _Tree) -> dict:
    """{(i, j): M_tree(i, j)} for j = i and j an ancestor of i (the rest is 0)"""
    t, e = tr.t, tr.e
    nv = t.nv
    comp = {i: list(tr.inertia(i)) for i in range(nv)}
    M = {}
    for i in range(nv - 1, -1, -1):
        S, ci = tr.S[i], comp[i]
        F = _apply(e, ci, S[:3], S[3:])
        M[(i, i)] = e.sum([(S[k], F[k]) for k in range(6)], float(t.armature))
        j = int(t.parent[i])
        while j >= 0:
            M[(i, j)] = _dot(e, tr.S[j], F)
            j = int(t.parent[j])
        par = int(t.parent[i])
        if par >= 0:
            comp[par] = [e.add(x, y) for x, y in zip(comp[par], ci)]
    return M


def _rnea_bias(tr: _Tree) -> list:
    t, e = tr.t, tr.e
    nv = t.nv
    F = {}
    for i in range(nv):
        tr.velocity(i)
        V, A, b = tr.V[i], tr.A[i], tr.inertia(i)
        f = _apply(e, b, A[:3], A[3:])
        L = _apply(e, b, V[:3], V[3:])
        x1, x2, x3 = _cross(e, V[:3], L[:3]), _cross(e, V[3:], L[3:]), _cross(e, V[:3], L[3:])
        F[i] = [e.add(f[r], x1[r], x2[r]) for r in range(3)] + [e.add(f[3 + r], x3[r]) for r in range(3)]
    h = [0.0] * nv
    for i in range(nv - 1, -1, -1):
        S = tr.S[i]
        h[i] = _dot(e, S, F[i])
        par = int(t.parent[i])
        if par >= 0:
            F[par] = [e.add(x, y) for x, y in zip(F[par], F[i])]
    return h


def _gravity(tr: _Tree) -> list:
    t, e = tr.t, tr.e
    nv = t.nv
    grav = [float(x) for x in t.gravity]
    comp = {i: list(tr.moments(i)) for i in range(nv)}
    g = [0.0] * nv
    for i in range(nv - 1, -1, -1):
        tr.kin(i)
        S, ci = tr.S[i], comp[i]
        n = _cross(e, grav, ci[1:4])  # h x (-gravity)
        sg = e.sum([(S[3 + k], grav[k]) for k in range(3)])
        g[i] = e.sum([(S[k], n[k]) for k in range(3)] + [(-1.0, ci[0], sg)])
        par = int(t.parent[i])
        if par >= 0:
            comp[par] = [e.add(x, y) for x, y in zip(comp[par], ci)]
    return g


def _path(t, link: int) -> list[int]:
    out = []
    while link >= 0:
        out.append(link)
        link = int(t.parent[link])
    return out


def _point_x(tr: _Tree, k: int) -> list:
    t, e = tr.t, tr.e
    link = int(t.point_link[k])
    tr.kin(link)
    off = [float(x) for x in t.point_offset[k]]
    return [e.sum([(tr.R[link][r + 3 * c], off[c]) for c in range(3)] + [(tr.p[link][r],)]) for r in range(3)]


def _jacobian(tr: _Tree, k: int) -> dict:
    """{tree joint j: the 6 rows of point k's Jacobian column j} for the joints on its path"""
    t, e = tr.t, tr.e
    link = int(t.point_link[k])
    if link < 0:
        return {}
    x = _point_x(tr, k)
    cols = {}
    for j in _path(t, link):
        S = tr.S[j]
        wx = _cross(e, S[:3], x)
        cols[j] = [e.add(S[3 + r], wx[r]) for r in range(3)] + list(S[:3])
    return cols


def _jdqd(tr: _Tree, k: int) -> list:
    t, e = tr.t, tr.e
    link = int(t.point_link[k])
    if link < 0:
        return [0.0] * 6
    tr.velocity(link)
    V, A = tr.V[link], tr.A[link]
    x = _point_x(tr, k)
    wx = _cross(e, V[:3], x)
    vx = [e.add(V[3 + r], wx[r]) for r in range(3)]
    a, b = _cross(e, A[:3], x), _cross(e, V[:3], vx)
    return [e.add(A[3 + r], a[r], b[r]) for r in range(3)] + list(A[:3])


# the doubles per joint of a kernel's work, shared by its parts: the link's rotation (9, column-major),
# origin (3) and motion subspace (6) from <m>_fk, its inertia at the world origin (10) from
# <m>_inertias, its spatial velocity and acceleration at q'' = 0 (6 + 6) from <m>_vel
_KIN, _BODY, _VEL = 18, 10, 12


class _Shared:
    """Which of the shared per-joint quantities are constants (folded into every part that reads
    them) and which sit in the work array k (an index)."""

    def __init__(self, nv: int):
        self.nv = nv
        self.R, self.p, self.S, self.body, self.V, self.A = {}, {}, {}, {}, {}, {}

    def prefill(self, tr: "_Tree", bodies: bool, vel: bool = False) -> None:
        tr.R.update(self.R)
        tr.p.update(self.p)
        tr.S.update(self.S)
        if bodies:
            tr.body.update(self.body)
        if vel:
            tr.V.update(self.V)
            tr.A.update(self.A)


def _store(e: _Body, values: list, base: int, out: list) -> list:
    """values into k[base ..]: a constant stays a constant (nothing stored); returns what a reader
    uses (the constant, or k[index]) and appends the stores to out"""
    used = []
    for r, v in enumerate(values):
        if _is_const(v):
            used.append(v)
        else:
            out.append(f"  k[{base + r}] = {v};")
            used.append(f"k[{base + r}]")
    return used


def _part(name: str, params: str, e: _Body, outputs: list, tail: list) -> str:
    """a static part: the statements the outputs need, then the tail (its stores or writes)"""
    voids = [f"  (void){x.split()[-1].lstrip('*')};" for x in params.split(", ")]
    return "\n".join([f"static void {name}({params}) {{", *voids, *e.live(outputs), *tail, "}", ""])


class _Coords:
    """the tree's outputs on the coordinates: M = T' Mt T + armature, f = T' ft, J = Jt T"""

    def __init__(self, t, nv: int):
        c = t.coupling
        self.t, self.nv = t, nv
        self.src = list(range(t.nv)) if c is None else [int(x) for x in c.source]
        self.mult = [1.0] * t.nv if c is None else [float(x) for x in c.multiplier]
        self.armature = 0.0 if c is None else float(c.armature)

    def mass(self, e: _Body, Mt: dict) -> dict:
        nv = self.nv
        terms: dict[tuple[int, int], list] = {}
        for (i, j), v in Mt.items():
            a, b = self.src[i], self.src[j]
            x = (self.mult[i] * self.mult[j], v)
            if i == j:
                terms.setdefault((a, a), []).append(x)
            else:  # M_tree is symmetric: (i, j) and (j, i) both land here
                lo, hi = min(a, b), max(a, b)
                terms.setdefault((lo, hi), []).append(x)
                if a == b:
                    terms[(lo, hi)].append(x)
        out = {}
        for (a, b), ts in terms.items():
            v = e.sum(ts, self.armature if a == b else 0.0)
            out[a + nv * b] = v
            out[b + nv * a] = v
        if self.armature:
            for a in range(nv):
                out.setdefault(a + nv * a, self.armature)
        return out

    def force(self, e: _Body, ft: list) -> dict:
        terms: dict[int, list] = {}
        for j, v in enumerate(ft):
            terms.setdefault(self.src[j], []).append((self.mult[j], v))
        return {a: e.sum(ts) for a, ts in terms.items()}

    def columns(self, e: _Body, cols: dict) -> dict:
        """a point's columns {tree joint: 6 values} on the coordinates: {(row, coordinate): value}"""
        terms: dict[int, list[list]] = {}
        for j, col in cols.items():
            acc = terms.setdefault(self.src[j], [[] for _ in range(6)])
            for r in range(6):
                acc[r].append((self.mult[j], col[r]))
        return {(r, a): e.sum(acc[r]) for a, acc in terms.items() for r in range(6)}


def _zero(name: str, size: int) -> str:
    return f"    for (i = 0; i < {size}; ++i) {name}[i] = 0.0;"


def _writes(name: str, values: dict) -> tuple[list, list]:
    """(the values, the lines writing the non-zero ones into name[index], index an expression)"""
    lines, vals = [], []
    for idx in sorted(values, key=lambda x: (len(str(x)), str(x))):
        v = values[idx]
        if _is_const(v) and v == 0.0:
            continue
        vals.append(v)
        lines.append(f"  {name}[{idx}] = {v!r};" if _is_const(v) else f"  {name}[{idx}] = {v};")
    return vals, lines


class _Parts:
    """The static parts of one robot's folded C (each emitted once) and which kernels call them."""

    def __init__(self, robot: Robot, t):
        self.robot, self.t, self.m = robot, t, robot.name
        self.nv, self.npts = robot.nv, len(robot.points)
        self.total_mass = float(robot.total_mass)
        self.sh = _Shared(t.nv)
        self.src: list[str] = []
        self.kin_words = _KIN * t.nv
        self.work = (_KIN + _BODY + _VEL) * t.nv
        self._fk()
        self._inertias()
        self._vel()

    def _fk(self) -> None:
        e = _Body()
        tr = _Tree(self.t, e)
        tail: list[str] = []
        outs = []
        for i in range(self.t.nv):
            tr.kin(i)
            base = _KIN * i
            self.sh.R[i] = _store(e, tr.R[i], base, tail)
            self.sh.p[i] = _store(e, tr.p[i], base + 9, tail)
            self.sh.S[i] = _store(e, tr.S[i], base + 12, tail)
            outs += tr.R[i] + tr.p[i] + tr.S[i]
        self.src.append(_part(f"{self.m}_part_fk", "const double *q, double *k", e, outs, tail))

    def tree(self, bodies: bool, vel: bool = False) -> tuple[_Body, _Tree]:
        e = _Body()
        tr = _Tree(self.t, e)
        self.sh.prefill(tr, bodies, vel)
        return e, tr

    def _vel(self) -> None:
        """every link's velocity and acceleration at q'' = 0, into k (what h and J' q' read)"""
        e, tr = self.tree(False)
        tail: list[str] = []
        outs = []
        base = (_KIN + _BODY) * self.t.nv
        for i in range(self.t.nv):
            tr.velocity(i)
            self.sh.V[i] = _store(e, tr.V[i], base + _VEL * i, tail)
            self.sh.A[i] = _store(e, tr.A[i], base + _VEL * i + 6, tail)
            outs += tr.V[i] + tr.A[i]
        self.src.append(_part(f"{self.m}_part_vel", "const double *qd, double *k", e, outs, tail))

    def _inertias(self) -> None:
        e, tr = self.tree(False)
        tail: list[str] = []
        outs = []
        for i in range(self.t.nv):
            b = tr.inertia(i)
            self.sh.body[i] = _store(e, b, self.kin_words + _BODY * i, tail)
            outs += b
        self.src.append(_part(f"{self.m}_part_inertias", "double *k", e, outs, tail))

    def coords(self) -> _Coords:
        return _Coords(self.t, self.nv)

    def crba(self) -> None:
        e, tr = self.tree(True)
        vals, lines = _writes("M", self.coords().mass(e, _crba(tr)))
        self.src.append(_part(f"{self.m}_part_crba", "const double *k, double *M", e, vals, lines))

    def rnea(self) -> None:
        e, tr = self.tree(True, vel=True)
        vals, lines = _writes("h", self.coords().force(e, _rnea_bias(tr)))
        self.src.append(_part(f"{self.m}_part_rnea", "const double *k, double *h", e, vals, lines))

    def gravity(self) -> None:
        e, tr = self.tree(False)
        vals, lines = _writes("g", self.coords().force(e, _gravity(tr)))
        self.src.append(_part(f"{self.m}_part_grav", "const double *k, double *g", e, vals, lines))

    def jacobian(self, point: int) -> None:
        """point's columns into J (rows 0..5, leading dimension ld; the rest of J is the caller's zeros)"""
        e, tr = self.tree(False)
        cols = self.coords().columns(e, _jacobian(tr, point))
        vals, lines = _writes("J", {f"{r} + ld * {a}" if a else str(r): v for (r, a), v in cols.items()})
        self.src.append(_part(f"{self.m}_part_jac{point}", "const double *k, double *J, int ld", e, vals, lines))

    def jdqd(self, point: int) -> None:
        e, tr = self.tree(False, vel=True)
        a = _jdqd(tr, point)
        vals, lines = _writes("a", dict(enumerate(a)))
        self.src.append(_part(f"{self.m}_part_jdqd{point}", "const double *k, double *a", e, vals, lines))


# the kinds the folded mode writes (drm_model.h's): the rest are the loops' or traced
FOLDED_KINDS = ("mass_matrix", "bias", "gravity", "jacobian", "jacobian_dot_qdot", "dynamics", "jacobians",
                "mass_bias_gravity", "mass_jacobians")
# the kinematic kinds the folded mode writes (the centre of mass's only for a robot with mass: one
# without has no centre of mass, and keeps the traced kernels' behaviour), each one part's
KIN_KINDS = ("point_positions", "link_poses", "com", "com_jacobian", "com_jacobian_dot_qdot")
_KIN_PARTS = {"point_positions": "positions", "link_poses": "poses", "com": "com", "com_jacobian": "comjac",
              "com_jacobian_dot_qdot": "comjdqd"}
# each kind's outputs, in drm_model.h's order
_OUTPUTS = {"mass_matrix": ("M",), "bias": ("h",), "gravity": ("g",), "jacobian": ("J",),
            "jacobian_dot_qdot": ("a",), "dynamics": ("M", "h", "g", "J"), "jacobians": ("J",),
            "mass_bias_gravity": ("M", "h", "g"), "mass_jacobians": ("M", "J")}


def _kin_parts(p: "_Parts", kinds: set) -> None:
    """the kinematic kernels' parts: the points' positions, the links' poses, the centre of mass,
    its Jacobian and its J' q'"""
    t, m = p.t, p.m
    if "point_positions" in kinds:
        e, tr = p.tree(False)
        vals = {}
        for k in range(p.npts):
            x = [float(v) for v in t.point_offset[k]] if int(t.point_link[k]) < 0 else _point_x(tr, k)
            vals.update({3 * k + r: x[r] for r in range(3)})
        v, lines = _writes("P", vals)
        p.src.append(_part(f"{m}_part_positions", "const double *k, double *P", e, v, lines))
    if "link_poses" in kinds:
        e, tr = p.tree(False)
        c = t.coupling
        vals = {}
        for i in range(p.nv):
            j = i if c is None else int(c.joint[i])
            R = tr.R[j]
            if t.frame is not None:  # a turned frame turned back: R_described = R_turned F
                F = [float(x) for x in t.frame[j]]
                R = [e.sum([(R[r + 3 * n], F[n + 3 * col]) for n in range(3)]) for col in range(3) for r in range(3)]
            vals.update({12 * i + r: v for r, v in enumerate(list(tr.p[j]) + list(R))})
        v, lines = _writes("poses", vals)
        p.src.append(_part(f"{m}_part_poses", "const double *k, double *poses", e, v, lines))
    inv = 1.0 / p.total_mass if p.total_mass > 0 else 0.0
    if "com" in kinds:
        e, tr = p.tree(False)
        mom = [tr.moments(i) for i in range(t.nv)]
        vals = {r: e.sum([(inv, mo[1 + r]) for mo in mom]) for r in range(3)}
        v, lines = _writes("c", vals)
        p.src.append(_part(f"{m}_part_com", "const double *k, double *c", e, v, lines))
    if "com_jacobian" in kinds:
        e, tr = p.tree(False)
        comp = {i: list(tr.moments(i)) for i in range(t.nv)}
        cols = {}
        for i in range(t.nv - 1, -1, -1):
            S, ci = tr.S[i], comp[i]
            if int(t.kind[i]) == 7:
                cols[i] = [e.sum([(S[3 + r], ci[0], inv)]) for r in range(3)]
            else:
                d = [e.sum([(ci[1 + r],), (-1.0, ci[0], tr.p[i][r])]) for r in range(3)]
                cols[i] = [e.mul(x, inv) for x in _cross(e, S[:3], d)]
            par = int(t.parent[i])
            if par >= 0:
                comp[par] = [e.add(x, y) for x, y in zip(comp[par], ci)]
        co = p.coords()
        terms: dict = {}
        for j, col in cols.items():
            for r in range(3):
                terms.setdefault((r, co.src[j]), []).append((co.mult[j], col[r]))
        v, lines = _writes("J", {r + 3 * a: e.sum(ts) for (r, a), ts in terms.items()})
        p.src.append(_part(f"{m}_part_comjac", "const double *k, double *J", e, v, lines))
    if "com_jacobian_dot_qdot" in kinds:
        e, tr = p.tree(False, vel=True)
        acc = [[], [], []]
        for i in range(t.nv):
            mi = float(t.mass[i])
            if mi == 0.0:
                continue
            cl = [float(x) for x in t.com[i]]
            R, V, A = tr.R[i], tr.V[i], tr.A[i]
            x = [e.sum([(R[r + 3 * n], cl[n]) for n in range(3)] + [(tr.p[i][r],)]) for r in range(3)]
            wx = _cross(e, V[:3], x)
            vx = [e.add(V[3 + r], wx[r]) for r in range(3)]
            a, b = _cross(e, A[:3], x), _cross(e, V[:3], vx)
            for r in range(3):
                acc[r] += [(mi * inv, A[3 + r]), (mi * inv, a[r]), (mi * inv, b[r])]
        v, lines = _writes("a", {r: e.sum(acc[r]) for r in range(3)})
        p.src.append(_part(f"{m}_part_comjdqd", "const double *k, double *a", e, v, lines))


def _kernel(p: _Parts, name: str, kind: str, point: int, n_in: int) -> str:
    """one kernel: the kinematics, then for each output wanted (res[r] not NULL) its parts"""
    m, nv = p.m, p.nv
    rows = 6 * p.npts
    lines = [f"int {name}(const double **arg, double **res, drm_int *iw, double *w, int mem) {{", "  int i;",
             "  (void)iw;", "  (void)mem;", "  (void)i;", f"  {m}_part_fk(arg[0], w);"]
    if kind in _KIN_PARTS:
        part, size = _KIN_PARTS[kind], {"point_positions": 3 * p.npts, "link_poses": 12 * nv, "com": 3,
                                        "com_jacobian": 3 * nv, "com_jacobian_dot_qdot": 3}[kind]
        if kind == "com_jacobian_dot_qdot":
            lines.append(f"  {m}_part_vel(arg[1], w);")
        lines += ["  if (res[0] != 0) {", _zero("res[0]", size), f"    {m}_part_{part}(w, res[0]);", "  }", "  return 0;",
                  "}", ""]
        return "\n".join(lines)
    outs = _OUTPUTS[kind]
    if "M" in outs or "h" in outs:
        lines.append(f"  {m}_part_inertias(w);")
    if "h" in outs or "a" in outs:
        lines.append(f"  {m}_part_vel(arg[1], w);")
    for r, o in enumerate(outs):
        lines.append(f"  if (res[{r}] != 0) {{")
        if o == "M":
            lines += [_zero(f"res[{r}]", nv * nv), f"    {m}_part_crba(w, res[{r}]);"]
        elif o == "h":
            lines += [_zero(f"res[{r}]", nv), f"    {m}_part_rnea(w, res[{r}]);"]
        elif o == "g":
            lines += [_zero(f"res[{r}]", nv), f"    {m}_part_grav(w, res[{r}]);"]
        elif o == "J" and kind == "jacobian":
            lines += [_zero(f"res[{r}]", 6 * nv), f"    {m}_part_jac{point}(w, res[{r}], 6);"]
        elif o == "J":
            lines.append(_zero(f"res[{r}]", rows * nv))
            lines += [f"    {m}_part_jac{k}(w, res[{r}] + {6 * k}, {rows});" for k in range(p.npts)]
        else:  # a: J' q'
            lines += [_zero(f"res[{r}]", 6), f"    {m}_part_jdqd{point}(w, res[{r}]);"]
        lines.append("  }")
    lines += ["  return 0;", "}", ""]
    return "\n".join(lines)


def folded_source(robot: Robot, functions: list) -> tuple[str, str]:
    """(C source, header) of ``<m>_folded``: each function (codegen/emit.py's FoldedFunction: name,
    kind, point, n_in, n_out) as one C function and its ``_work`` (the shared per-joint quantities
    in w: (18 + 10 + 12) doubles per tree joint), over static parts each written once: the
    kinematics (``<m>_fk``), the links' inertias, their velocities, CRBA, RNEA, gravity, and each
    point's Jacobian columns and J' q'."""
    m = robot.name
    t = tree_arrays(robot, coupled=True)
    p = _Parts(robot, t)
    kinds = {fn.kind for fn in functions}
    _kin_parts(p, kinds)
    if not kinds & {"bias", "dynamics", "mass_bias_gravity", "jacobian_dot_qdot", "com_jacobian_dot_qdot"}:
        p.src = [x for x in p.src if not x.startswith(f"static void {m}_part_vel(")]
    if kinds & {"mass_matrix", "dynamics", "mass_bias_gravity", "mass_jacobians"}:
        p.crba()
    if kinds & {"bias", "dynamics", "mass_bias_gravity"}:
        p.rnea()
    if kinds & {"gravity", "dynamics", "mass_bias_gravity"}:
        p.gravity()
    if kinds & {"jacobian", "dynamics", "jacobians", "mass_jacobians"}:
        for k in range(len(robot.points)):
            p.jacobian(k)
    for k in sorted({fn.point for fn in functions if fn.kind == "jacobian_dot_qdot"}):
        p.jdqd(k)
    src = [f"/* The {m} folded kernels (per-joint bodies, constants folded, the recursion unrolled), written",
           " * by codegen/folded.py: do not edit. */",
           "#include <math.h>",
           f'#include "{m}_folded.h"', "", *p.src]
    hdr = []
    for fn in functions:
        n = fn.name()
        src.append(_kernel(p, n, fn.kind, fn.point, fn.n_in()))
        src += [f"int {n}_work(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w) {{",
                f"  if (sz_arg) *sz_arg = {fn.n_in()};",
                f"  if (sz_res) *sz_res = {fn.n_out()};",
                "  if (sz_iw) *sz_iw = 0;",
                f"  if (sz_w) *sz_w = {p.work};",
                "  return 0;",
                "}",
                ""]
        hdr += [f"int {n}(const double **arg, double **res, drm_int *iw, double *w, int mem);",
                f"int {n}_work(drm_int *sz_arg, drm_int *sz_res, drm_int *sz_iw, drm_int *sz_w);"]
    header = _c_header(f"The {m} folded kernels", f"DRM_FOLDED_{m.upper()}_H", "drm_model.h", hdr)
    header[0] = header[0].replace("codegen/tree.py", "codegen/folded.py")
    return "\n".join(src), "\n".join(header)
