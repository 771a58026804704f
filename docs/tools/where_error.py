"""Where along a synthesized pair's run its tracking error accrues (docs/library.md, "Measured").

Reads a `reach paper` data directory (`--data-dir`, default `reach-data`): its database's runs and their MCAP
recordings. For every C_low + tau_ff run of a pair `A-to-B` (A != B) with its references (the run of A just
before it and of B just after it, at the same kappa, as `reach paper` makes them) it splits the run's time
where its desired path leaves A's (by more than TOL rad on a joint, default 2e-3) and where it joins B's
for good (B's path ends where the pair's does), and reports each part's share of the pair's Sigma over its
references' mean Sigma: `pre` (on A's own samples), `blend` (between the first switch's start and the last
switch's end, the stretch of a middle demonstration included), `post` (on B's), beside what the references
themselves accrued in the same time (`b_pre`, `b_mid`, `b_post`).

    python3 docs/tools/where_error.py DATA_DIR [TOL]

Needs `mcap` and `mcap-ros2-support` (.ci/requirements.txt) and numpy; not a product dependency.
"""
import sqlite3
import sys

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main(data, tol):
    db = sqlite3.connect(f"file:{data}/reach.sqlite3?mode=ro", uri=True)
    runs = list(
        db.execute(
            "select id, cmp_name, time_scale, recording from runs "
            "where controller = 'C_low+tau_ff' and status = 'completed' order by id"
        )
    )

    def beside(rid, name, kappa, before):
        c = [r for r in runs if r[1] == name and r[2] == kappa and ((r[0] < rid) if before else (r[0] > rid))]
        return (c[-1] if before else c[0])[3] if c else None

    cache = {}

    def load(rec):
        if rec not in cache:
            t, qd, e = [], [], []
            with open(f"{data}/{rec}", "rb") as f:
                for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                    t.append(m.time)
                    qd.append(m.q_desired)
                    e.append(m.tracking_error)
            cache[rec] = (np.array(t), np.array(qd), np.array(e))
        return cache[rec]

    def at(run, times):
        t, qd, e = run
        i = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
        return qd[i], e[i]

    rows = []
    for rid, cmp, kappa, rec in runs:
        if "-to-" not in cmp:
            continue
        a, b = cmp.split("-to-")
        ra, rb = beside(rid, a, kappa, True), beside(rid, b, kappa, False)
        if a == b or ra is None or rb is None:
            continue
        p, ref_a, ref_b = load(rec), load(ra), load(rb)
        t, e = p[0], p[2]
        offset = t[-1] - ref_b[0][-1]
        qa, ea = at(ref_a, t)
        qb, eb = at(ref_b, t - offset)
        da = np.abs(p[1] - qa).max(1)
        da[t > ref_a[0][-1]] = np.inf
        db_ = np.abs(p[1] - qb).max(1)
        db_[t - offset < 0] = np.inf
        s0 = t[np.argmax(da > tol)]
        s1 = t[len(t) - 1 - np.argmax(db_[::-1] > tol)]
        n, ref = len(e), 0.5 * (ref_a[2].mean() + ref_b[2].mean())
        pre, mid, post = t < s0, (t >= s0) & (t <= s1), t > s1
        part = lambda x, m: x[m].sum() / n / ref
        rows.append(
            dict(pair=cmp, kappa=kappa, ratio=e.mean() / ref, s0=s0, s1=s1,
                 pre=part(e, pre), mid=part(e, mid), post=part(e, post), time_mid=mid.mean(),
                 b_pre=part(ea, pre), b_mid=part(0.5 * (ea + eb), mid), b_post=part(eb, post))
        )
    print(f"{'pair':28s} {'κ':>3s} {'ratio':>6s} {'blend [s]':>13s} {'pre':>5s} {'blend':>5s} {'post':>5s} "
          f"{'t_bl':>5s} {'b_pre':>6s} {'b_mid':>6s} {'b_post':>6s}")
    for r in sorted(rows, key=lambda r: -r["ratio"]):
        print(f"{r['pair']:28s} {r['kappa']:3.0f} {r['ratio']:6.2f} {r['s0']:6.2f}-{r['s1']:6.2f} {r['pre']:5.2f} "
              f"{r['mid']:5.2f} {r['post']:5.2f} {r['time_mid']:5.2f} {r['b_pre']:6.2f} {r['b_mid']:6.2f} "
              f"{r['b_post']:6.2f}")
    for name, rs in (("all rows", rows), ("rows over 2.5x", [r for r in rows if r["ratio"] > 2.5])):
        if not rs:
            continue
        total = sum(r["ratio"] for r in rs)
        excess = total - sum(r["b_pre"] + r["b_mid"] + r["b_post"] for r in rs)
        mid = sum(r["mid"] for r in rs)
        print(f"{name} ({len(rs)}): {mid / total:.0%} of Σ between the first switch's start and the last's end, "
              f"{np.mean([r['time_mid'] for r in rs]):.0%} of the time; there {mid - sum(r['b_mid'] for r in rs):.1f} "
              f"of the {excess:.1f} by which the pairs exceed their references (in units of a reference's Σ)")


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 2e-3)
