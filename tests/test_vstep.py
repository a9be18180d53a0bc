"""vstep.c: the internal RK4 steps of a communication step in one compiled call give the same numbers as the
same steps driven from Python stage by stage (vkernel.rk4_step), bit for bit, the bogie-frame part contacts
included (tests/test_vstep_body_track.py compares those with their numpy reference)."""
import numpy as np
import pytest

from vehicle_component import vkernel
from vehicle_testing import contact_model

STEP_S = 4e-4                        # communication step: 4 internal steps of 1e-4 s


def _count_calls(monkeypatch):
    """(internal steps done in vstep.c, internal steps asked of it) over the test, counted around the call."""
    calls = []
    orig = vkernel.VehicleKernel.steps

    def counted(self, model, t_end, n):
        done = orig(self, model, t_end, n)
        calls.append((done[0], n))
        return done

    monkeypatch.setattr(vkernel.VehicleKernel, "steps", counted)
    return calls


def _history(m, state, one_call, n_comm, lower_bogie_m=0.45):
    """State, arc lengths, contact diagnostics and control-point kinematics after every communication step."""
    m.restore_state(state)
    if lower_bogie_m:
        y = m._y.copy()
        y[5] -= lower_bogie_m                      # front bogie frame lowered: its parts near the rails
        m.set_state_vector(y)
    m.step_in_one_call = one_call
    F = np.zeros((m.n_cp, 3))
    F[5] = (1e3, -2e4, 5e3)                        # a constant wall force on one control point (Q_i,v)
    m.set_cp_forces_N(F)
    rows = []
    for k in range(n_comm):
        if k == 100:
            m.fail_element("journal.ws2.left", m.time_s)
        m.step(STEP_S)
        rows.append(np.r_[m.time_s, m._y, m._s_ws, m.contact_diag, m.cp_state().reshape(-1)])
    return np.array(rows), m.outputs()


@pytest.fixture(scope="module")
def derailed():
    m = contact_model(start="derailed")
    return m, m.save_state()


def test_one_call_equals_python_driven_over_2000_steps_derailing(derailed, monkeypatch):
    m, state = derailed
    calls = _count_calls(monkeypatch)
    a, out_a = _history(m, state, True, 500)
    done, asked = np.array(calls).T
    assert asked.sum() == 2000 and done[:100].sum() == 400      # intact journal: every step in the one call
    b, out_b = _history(m, state, False, 500)
    assert len(calls) == 500                                                  # Python-driven: never called
    assert np.array_equal(a, b)
    assert out_a == out_b
    assert max(out_a[f"wheel[{j}].derailed"] for j in range(1, 9)) == 1.0   # wheels off the rails


def test_frame_parts_on_the_ground_in_the_one_call_are_exact(derailed, monkeypatch):
    """The front frame lowered into the ground: the bogie-frame part contacts act in the first stages, and every
    step still runs in the one call (vstep.c evaluates them, vs_body_track), with the Python-driven result."""
    m, state = derailed
    calls = _count_calls(monkeypatch)
    a, out_a = _history(m, state, True, 60, lower_bogie_m=0.45)
    done, asked = np.array(calls).T
    assert np.array_equal(done, asked) and done.sum() == 240              # no fallback
    stages = []
    orig = type(m)._body_track_add_derivative

    def counted(self, y, k):
        k0 = k.copy()
        orig(self, y, k)
        stages.append(np.abs(k - k0).max())

    monkeypatch.setattr(type(m), "_body_track_add_derivative", counted)
    b, out_b = _history(m, state, False, 60, lower_bogie_m=0.45)
    assert sum(s > 1.0 for s in stages) >= 5         # parts engaged (frame thrown up: > 100 m/s² at first)
    assert np.array_equal(a, b)
    assert out_a == out_b


def test_control_point_kinematics_match_numpy(derailed):
    m, state = derailed
    m.restore_state(state)
    m.step_in_one_call = True
    m.step(STEP_S)
    pos, vel = m._cp_kinematics()                        # numpy reference (rotations.rotation_matrices)
    c = m.cp_state()
    assert np.allclose(c[:, :3], pos, rtol=0, atol=1e-12)
    assert np.allclose(c[:, 3:], vel, rtol=0, atol=1e-12 * max(1.0, np.abs(vel).max()))
    y = m._y.copy()
    y[1] += 0.01
    m.set_state_vector(y)                                # a new state: computed again, not the step's buffer
    assert np.allclose(m.cp_state()[:, :3], m._cp_kinematics()[0], rtol=0, atol=1e-12)


def test_compiled_outputs_match_the_numpy_reference(derailed):
    """outputs() with the compiled kernels (body offsets and wheelset kinematics in vkernel.c) against a
    numpy-backend model in the same state: the same names in the same order, the same values to rounding."""
    from vehicle_component import VehicleModel, load_vehicle_parameters
    from vehicle_testing import ETR500

    m, state = derailed
    m.restore_state(state)
    m.step(STEP_S)
    ref = VehicleModel(load_vehicle_parameters(ETR500), speed_m_s=m.speed_m_s, backend="numpy")
    ref.initialize("nominal")
    ref.restore_state(m.save_state())
    a, b = m.outputs(), ref.outputs()
    assert list(a) == list(b) == VehicleModel.output_names()
    va, vb = np.array(list(a.values())), np.array(list(b.values()))
    assert np.allclose(va, vb, rtol=1e-9, atol=1e-9)
    assert sum(a[f"wheel[{j}].derailed"] for j in range(1, 9)) > 0                  # flags from a derailed state


def test_outputs_in_one_call_equal_the_assembled_outputs_bit_for_bit(derailed):
    """output_array in one compiled call (vstep.c vs_outputs) against output_array_assembled (body offsets,
    contact result, extras and track outputs assembled in numpy from their compiled parts) after every step of
    a derailing run with the front frame on the ground and a wall force on a control point: the same numbers
    bit for bit, and the same effect on the contact's diagnostics accumulator (one evaluation each)."""
    from vehicle_component.contact.model import ContactResult

    m, state = derailed
    m.restore_state(state)
    y = m._y.copy()
    y[5] -= 0.45                                   # front bogie frame lowered: its parts on the ground
    m.set_state_vector(y)
    F = np.zeros((m.n_cp, 3))
    F[5] = (1e3, -2e4, 5e3)
    m.set_cp_forces_N(F)
    seen = np.zeros(4)
    for k in range(150):
        if k == 20:
            m.fail_element("journal.ws2.left", m.time_s)
        m.step(STEP_S)
        acc0 = m.contact._acc.copy()
        fast = m.output_array()
        acc1 = m.contact._acc.copy()
        res, s = m.contact_result()                 # the one call's contact, kept as contact_result
        assert isinstance(res, ContactResult)
        m._last_contact = None
        m.contact._acc[:] = acc0                    # as before the one call
        ref = m.output_array_assembled()
        acc2 = m.contact._acc.copy()
        assert np.array_equal(fast, ref), (k, np.flatnonzero(fast != ref))
        assert np.array_equal(res.Q_N, m.contact_result()[0].Q_N) and np.array_equal(s, m.contact_result()[1])
        assert np.array_equal(acc1, acc2)
        o = dict(zip(m.output_names(), fast))
        seen = np.maximum(seen, [max(o[f"wheel[{j}].derailed"] for j in range(1, 9)), o["diag.max_overlap_track_m"],
                                 o["diag.max_overlap_frame_m"], abs(o["track.speed_loss"])])
    assert seen[0] == 1.0 and seen[1] > 0 and seen[3] > 0        # derailed wheels, part overlaps, speed loss
