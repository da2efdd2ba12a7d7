"""A history row's one pass over the interactions (ShearTest.forces_and_energy) gives what the
per-link route gives: each link's (Fn, Fs) from its own interaction (law.real_interaction; Fs
along law.tangent, as the law's engine takes it, not through the cross product that the pass and
law.scalar_forces share), the other real contacts, and elastic_energy(), digit for digit."""
from pathlib import Path

import numpy as np
import pytest

check_law = pytest.importorskip("yade_scripts.model.check_law")
from materials import numerics  # noqa: E402
from yade_scripts.model.law import real_interaction, scalar_forces, tangent  # noqa: E402
from yade_scripts.model.shear_test import ShearTest  # noqa: E402
from yade import O, Vector3, utils  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def along_tangent(i):
    n = i.geom.normal
    return i.phys.normalForce.dot(n), i.phys.shearForce.dot(tangent(n))


def per_link_route(st):
    links = st.a.law.links
    fn, fs = np.zeros(len(links)), np.zeros(len(links))
    for k, (a, b) in enumerate(links):
        i = real_interaction(a, b)
        if i is not None:
            fn[k], fs[k] = along_tangent(i)
            assert scalar_forces(i) == (fn[k], fs[k])
    linked = set(links)
    contacts = sorted((i.id1, i.id2) + along_tangent(i) for i in O.interactions
                      if (min(i.id1, i.id2), max(i.id1, i.id2)) not in linked)
    return fn, fs, contacts


def test_one_pass_equals_per_link_route(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)   # the config names its specimen and loading files from the repository
    _, spec, loading, cases = check_law.load_config("configs/check-law.json")   # a small specimen that fails
    monkeypatch.chdir(tmp_path)   # JCFpm writes its crack file in the working folder
    case = {"case_id": "recording", "specimen": spec, "loading": loading, "material": cases["plain"],
            "numerics": numerics.load()}
    st = ShearTest(case, tmp_path / "out")
    st.build()
    st.start_loading()
    seen = {"cracked": False, "contacts": False}
    for k in range(61):   # to well past the peak: intact, cracked and separated links
        if k < 60:
            O.run(100, True)
        else:   # contacts between disks that share no link are rare: make one (a disk pushed onto its second neighbour)
            xy = st.a.positions()
            linked = set(st.a.links)
            a, b = min(((i, j) for i in range(len(xy)) for j in range(i + 1, len(xy)) if (i, j) not in linked),
                       key=lambda p: np.hypot(*(xy[p[1]] - xy[p[0]])))
            d = (xy[b] - xy[a]) / np.hypot(*(xy[b] - xy[a]))
            O.bodies[b].state.pos = Vector3(*(xy[a] + d * 1.99 * st.geo.radius), 0.0)
            utils.createInteraction(int(a), int(b))   # the collider would wait for its verlet distance
            O.step()
        fn, fs, contacts, e = st.forces_and_energy()
        ref_fn, ref_fs, ref_contacts = per_link_route(st)
        assert np.array_equal(fn, ref_fn) and np.array_equal(fs, ref_fs)
        assert sorted(map(tuple, contacts.tolist())) == ref_contacts
        assert e == st.elastic_energy()
        seen["cracked"] |= any(s != 0 for s in st.a.law.state)
        seen["contacts"] |= len(ref_contacts) > 0
        snap = st.snapshot({}, (fn, fs, contacts, e))
        assert np.array_equal(snap["Fn"], ref_fn) and snap["links"].shape == (len(st.a.links), 2)
    assert seen["cracked"], "the specimen must crack, or the check says nothing about cracked links"
    assert seen["contacts"], "some non-link contact must carry force, or the contact rows are not checked"
