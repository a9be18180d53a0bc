"""Vehicle.fmu: a thin pythonfmu slave over ``vehicle_component.VehicleModel`` (docs/interface.md, docs/model.md "Vehicle").

Variables:
- parameters (fixed): ``vehicle`` (String: a parameter file bundled in resources/vehicles, e.g. "etr500", or
  a path), every physics parameter of ``VehicleModel.parameter_list()`` under its own name (``carbody.mass``,
  ``primary.kz``, ``track.cant_m``, ``model.speed``, ...) with unit and description (defaults: the bundled
  ETR 500 file), ``model.wheel_rail_contact`` (Boolean; false = no wheel-rail contact, for tests),
  ``model.backend`` (String: "compiled", the default, or "numpy"; ``model.backend_in_use`` reads back what
  runs), ``contact.ground_friction`` (mu_g of ``ContactParameters``: derailed wheels and axle parts on the
  flat ground), and the
  initial state ``initial.start`` (0 equilibrium, 1 nominal, 2 derailed) with ``initial.lateral_offset``
  (m), ``initial.yaw`` (rad), ``initial.lateral_speed`` (m/s) for the derailed start (defaults: those of
  ``vehicle_component.initial_state.derailed_state``);
- parameters (tunable): ``failed.<element>`` (Boolean) for every suspension element (``primary.ws2.left``,
  ...): setting it true at time t fails that element from t on (``VehicleModel.fail_element``) — the
  scenario's journal-failure event;
- inputs: ``cp[i].Fx/Fy/Fz`` (N, global, force ON the vehicle at control point i, held over the step);
- outputs: ``cp[i].x/y/z`` (m), ``cp[i].vx/vy/vz`` (m/s) for the 32 control points (docs/interface.md), then every entry of
  ``VehicleModel.outputs()`` (body states, ``wheel[j].Q``, ``wheel[j].Y``, ``wheel[j].derailed``, ...,
  ``wheel[j].state`` and the track-structure outputs of ``vehicle_component.track_coupling.track_output_names``).
- the track structure: ``track.structure`` (0 flat ground, 1 sleepers, ballast and rails on fastenings) and
  its parameters ``track.<name>`` (docs/scenario.md); every fastening that fails is logged with its rail,
  position and mode.

The control-point kinematics are computed every step (in the compiled step call); the other outputs
(``VehicleModel.outputs()``) only when the importer reads one of them, never for a state save
(``fmi2GetFMUstate`` copies the state). A parameter set by the importer overrides the value of the parameter file; the model is built and
initialised on entering initialization mode, and built again on leaving it when a fixed parameter was set in
between. ``canGetAndSetFMUstate``: ``VehicleModel.save_state()`` plus
the inputs. Bundles vehicle_component, the vehicle parameter files and a pure-Python PyYAML (the parameter
files are YAML), so it runs with numpy and scipy only.
"""
import os
import re

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from dcw_fmu_support import FastReals, report_errors, add_bool, add_int, add_real
from vehicle_component import VehicleModel, load_vehicle_parameters
from vehicle_component.contact.params import ContactParameters

N_CP = 32                     # control points of the vehicle (vehicle_component.topology; checked at build)
# contact parameters of the FMU: name -> (ContactParameters field, unit, description); the vehicle's
# prototype is built without the contact tables, so they are declared here
CONTACT_PARAMETERS = {
    "contact.ground_friction": ("ground_friction", None, "mu_g: Coulomb friction of derailed wheels and axle parts "
                                "on the flat ground (track.structure = 0; with 1 the ballast's is "
                                "track.ballast.wheel_friction); assumed within 0.3-0.5 (ContactParameters)"),
}
START_MODES = ("equilibrium", "nominal", "derailed")
BACKENDS = ("compiled", "numpy")           # model.backend -> VehicleModel(backend="c" / "numpy")
_UNIT_RULES = [
    (re.compile(r"^time$"), "s"), (re.compile(r"\.(x|y|z|s_track|y_track|z_track)$"), "m"),
    (re.compile(r"\.(yaw|roll|pitch|yaw_track|yaw_rel_carbody)$"), "rad"), (re.compile(r"\.v[xyz]$"), "m/s"),
    (re.compile(r"\.w[xyz]$"), "rad/s"), (re.compile(r"\.(Q|Y)$"), "N"), (re.compile(r"force$"), "N"),
    (re.compile(r"^diag\..*_m$"), "m"),
    (re.compile(r"_F[xyz]$"), "N"), (re.compile(r"\.rail_roll_(left|right)$"), "rad"),
    (re.compile(r"^track\.speed_loss$"), "m/s"),
]


def _derailed_defaults():
    """The derailed-start options and their defaults, as vehicle_component.initial_state declares them."""
    import inspect

    from vehicle_component import initial_state

    sig = inspect.signature(initial_state.derailed_state).parameters
    return {k: float(sig[k].default) if k in sig else 0.0
            for k in ("lateral_offset_m", "yaw_rad", "lateral_speed_m_s")}


def _unit_of(name):
    for rx, unit in _UNIT_RULES:
        if rx.search(name):
            return unit
    return None


def _fmi_unit(unit):
    """The unit declared on the FMU: none for dimensionless values and for units that depend on another
    parameter (the Bekker moduli, N/m^(n+1) and N/m^(n+2): their unit stays in the description)."""
    return None if unit in (None, "", "1", "-") or "(n" in unit else unit


class Vehicle(Fmi2Slave):
    author = "dcw-cosim"
    description = "Railway vehicle, 7 rigid bodies / 42 DOF, wheel-rail contact tables (paper Eqs. 1-2)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.vehicle = "etr500"
        self.backend = "compiled"
        self.wheel_rail_contact = True
        self.start_mode = 0
        self.init_opts = _derailed_defaults()
        self.overrides = {}
        proto = VehicleModel(load_vehicle_parameters(self._vehicle_file()), contact=None)
        if proto.n_cp != N_CP:
            raise RuntimeError(f"Vehicle.fmu declares {N_CP} control points; the vehicle has {proto.n_cp}")
        self.param_values = {n: v for n, v, _, _ in proto.parameter_list()}
        self.register_variable_string()
        for name, value, unit, desc in proto.parameter_list():
            add_real(self, name, "parameter", _fmi_unit(unit), desc if _fmi_unit(unit) or "(n" not in unit
                     else f"{desc}; unit {unit}",
                     getter=(lambda n=name: self.overrides.get(n, self.param_values[n])),
                     setter=(lambda v, n=name: self.overrides.__setitem__(n, float(v))), variability="fixed")
        cdef = ContactParameters()
        for name, (field, unit, desc) in CONTACT_PARAMETERS.items():
            add_real(self, name, "parameter", unit, desc, variability="fixed",
                     getter=(lambda n=name, f=field: self.overrides.get(n, getattr(cdef, f))),
                     setter=(lambda v, n=name: self.overrides.__setitem__(n, float(v))))
        add_bool(self, "model.wheel_rail_contact", "parameter", "wheel-rail contact on (false: none, for tests)",
                 getter=lambda: self.wheel_rail_contact, setter=lambda v: setattr(self, "wheel_rail_contact", bool(v)),
                 variability="fixed")
        add_int(self, "initial.start", "parameter", "initial state: 0 equilibrium, 1 nominal, 2 derailed",
                getter=lambda: self.start_mode, setter=lambda v: setattr(self, "start_mode", int(v)),
                variability="fixed")
        for name, key, unit, desc in (("initial.lateral_offset", "lateral_offset_m", "m", "derailed start: lateral offset"),
                                      ("initial.yaw", "yaw_rad", "rad", "derailed start: yaw angle"),
                                      ("initial.lateral_speed", "lateral_speed_m_s", "m/s", "derailed start: lateral speed")):
            add_real(self, name, "parameter", unit, desc, getter=(lambda k=key: self.init_opts[k]),
                     setter=(lambda v, k=key: self.init_opts.__setitem__(k, float(v))), variability="fixed")
        self.element_names = list(proto.elements.names) + sorted(proto.elements.groups)   # elements, then
        # the named multi-element failures (journal.ws{w}.{side}: a fractured journal)
        self.failure_parts = proto.elements.groups           # group -> its element names
        self.failed = {e: False for e in self.element_names}
        for e in self.element_names:
            what = (f"journal of axle box {e.removeprefix('journal.')} fractured: spring, stop, guide and seat"
                    " of the box gone" if e in self.failure_parts else f"suspension element {e} has failed")
            add_bool(self, f"failed.{e}", "parameter", f"{what} (set true to fail it now)",
                     getter=(lambda e=e: self.failed[e]), setter=(lambda v, e=e: self._fail(e, v)),
                     variability="tunable")
        io = self.io = FastReals()
        for i in range(1, N_CP + 1):
            for c in "xyz":
                io.input(self, f"cp[{i}].F{c}", "N", f"force {c} ON the vehicle at control point {i}, global frame")
        cp_names = list(proto.cp_names)
        self.sl_pos = []
        for i in range(1, N_CP + 1):
            for c in "xyz":
                io.output(self, f"cp[{i}].{c}", "m", f"{c} of control point {i} ({cp_names[i - 1]}), global frame")
            for c in "xyz":
                io.output(self, f"cp[{i}].v{c}", "m/s", f"velocity {c} of control point {i} ({cp_names[i - 1]})")
        self.out_start = len(io.out_names)
        self.out_names = list(proto_outputs(proto).keys())
        for name in self.out_names:
            io.output(self, name, _unit_of(name), f"vehicle output {name}")
        io.finalize(len(self.vars))
        self.model = None
        self._backend_note = None            # (message, status) for the first doStep
        self._stale = True
        self.time = 0.0

    def register_variable_string(self):
        from pythonfmu.variables import String
        from pythonfmu import Fmi2Causality, Fmi2Variability
        from pythonfmu.enums import Fmi2Initial

        self.register_variable(String("vehicle", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                      description="vehicle parameter file: name in resources/vehicles or a path",
                                      getter=lambda: self.vehicle, setter=lambda v: setattr(self, "vehicle", v)),
                               nested=False)
        self.register_variable(String("model.backend", causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.fixed, getter=lambda: self.backend,
                                      setter=self._set_backend, description="'compiled' (the C kernels shipped in "
                                      "resources/binaries) or 'numpy' (the reference implementation, ~10x slower)"),
                               nested=False)
        self.register_variable(String("model.backend_in_use", causality=Fmi2Causality.calculatedParameter,
                                      variability=Fmi2Variability.fixed, initial=Fmi2Initial.calculated,
                                      getter=self._backend_in_use, description="backend of the vehicle's "
                                      "right-hand side and wheel-rail contact: 'compiled' or 'numpy'"),
                               nested=False)

    def _set_backend(self, value):
        if value not in BACKENDS:
            raise ValueError(f"Vehicle.fmu: model.backend = {value!r}; use one of {', '.join(BACKENDS)}")
        self.backend = value

    def _backend_in_use(self):
        m = self.model
        if m is None:
            return "numpy" if self.backend == "numpy" else "compiled"
        numpy_used = "numpy" in (m.rhs_backend, getattr(m.contact, "backend", "c"))
        return "numpy" if numpy_used else "compiled"

    def _vehicle_file(self):
        v = self.vehicle
        if os.path.isfile(v):
            return v
        here = self.resources or os.path.dirname(os.path.abspath(__file__))
        return os.path.join(here, "vehicles", v if v.endswith(".yaml") else v + ".yaml")

    def _fail(self, element, value):
        value = bool(value)
        if value and not self.failed[element] and self.model is not None:
            self.model.fail_element(element, self.model.time_s)
            self.log(f"t = {self.model.time_s:.6f} s: suspension element {element} failed")
        self.failed[element] = value or self.failed[element]
        if value:                         # a fractured journal: its parts read as failed too
            for part in self.failure_parts.get(element, ()):
                self.failed[part] = True

    def _build(self):
        params = load_vehicle_parameters(self._vehicle_file())
        model = VehicleModel(params, contact="default" if self.wheel_rail_contact else None,
                             backend="numpy" if self.backend == "numpy" else "auto")
        for name, value in self.overrides.items():
            if name in CONTACT_PARAMETERS and model.contact is None:
                raise ValueError(f"Vehicle.fmu: {name} = {value} is set, but model.wheel_rail_contact = false "
                                 "builds no contact to apply it to; set one or the other")
            model.set_parameter(name, value)
        model.initialize(start=START_MODES[self.start_mode],
                         **(self.init_opts if START_MODES[self.start_mode] == "derailed" else {}))
        for e, f in self.failed.items():
            if f:
                model.fail_element(e, model.time_s)
        self.model = model
        self._built_with = self._build_inputs()
        contact_backend = getattr(model.contact, "backend", "none")
        numpy_used = self._backend_in_use() == "numpy"
        # said at the first doStep: pythonfmu forwards messages queued during initialization only then
        self._backend_note = (f"backends: vehicle right-hand side {model.rhs_backend}, wheel-rail contact "
                              f"{contact_backend}" + (" (numpy reference path, as asked: same equations, ~10x "
                              "slower, not bit-identical to the compiled path)" if numpy_used else ""),
                              Fmi2Status.ok)
        self._refresh()

    def _refresh(self):
        """Control-point kinematics now (computed by the compiled step itself); the other outputs
        (VehicleModel.outputs(), ~1-2 ms) only when the importer reads one of them."""
        self.io.out[:N_CP * 6] = self.model.cp_state().reshape(-1)      # (N_CP, 6): x, y, z, vx, vy, vz
        self._stale = True

    def _refresh_outputs(self):
        vals = self.model.output_array()          # the values of outputs(), in out_names order
        self.io.out[self.out_start:self.out_start + vals.size] = vals
        self._stale = False

    def _build_inputs(self):
        """The fixed parameters the model is built from: a change after the build (FMI 2.0 lets a master set
        them in initialization mode) rebuilds it on leaving initialization mode."""
        return (self.vehicle, self.backend, self.wheel_rail_contact, self.start_mode,
                tuple(sorted(self.init_opts.items())), tuple(sorted(self.overrides.items())))

    @report_errors
    def enter_initialization_mode(self):
        self._build()

    @report_errors
    def exit_initialization_mode(self):
        if self.model is None or self._built_with != self._build_inputs():
            self._build()

    def get_real(self, vrs):
        if self.model is None:
            return super().get_real(vrs)
        entry = self.io.read_entry(vrs)          # remembered for the lists read last (FastReals)
        if self._stale and self._reads_outputs(entry):
            self._refresh_outputs()
        vals = self.io.values(entry)
        return vals if vals is not None else super().get_real(vrs)

    def _reads_outputs(self, entry):
        """Whether the list of a FastReals.read_entry holds one of the outputs() values (kept in the entry)."""
        if entry[3] is None:
            entry[3] = bool((entry[1] >= self.out_start).any())
        return entry[3]

    def set_real(self, vrs, values):
        if not self.io.set(vrs, values):
            super().set_real(vrs, values)

    @report_errors
    def do_step(self, current_time, step_size):
        if self._backend_note is not None:
            self.log(self._backend_note[0], status=self._backend_note[1])
            self._backend_note = None
        self.model.set_cp_forces_N(self.io.inp.reshape(N_CP, 3))
        self.model.step(step_size, t_start_s=current_time)
        self._log_fastening_failures()
        self._refresh()
        return True

    def _log_fastening_failures(self):
        failures = getattr(self.model.contact, "new_failures", None)
        if failures:
            modes = {1: "lateral force", 2: "uplift", 3: "roll", 4: "run under by a wheel"}
            for rail, x, mode in failures:
                self.log(f"t = {self.model.time_s:.6f} s: fastening failed: {('left', 'right')[rail]} rail at "
                         f"x = {x:.2f} m ({modes.get(mode, mode)})")
            failures.clear()

    def _get_fmu_state(self):
        """A copy of the state; stale outputs stay stale (they are a function of the model state, computed
        after a restore when read)."""
        return {"model": self.model.save_state(), "io": self.io.snapshot(), "failed": dict(self.failed),
                "stale": self._stale}

    def _set_fmu_state(self, state):
        self.model.restore_state(state["model"])
        self.io.restore(state["io"])
        self.failed = dict(state["failed"])
        self._stale = state["stale"]


def proto_outputs(model):
    """VehicleModel.outputs() — at build time (no initial state yet) the names with zeros."""
    try:
        return model.outputs()
    except Exception:
        if getattr(model, "_names_cache", None) is None:
            raise
        return model._names_cache
