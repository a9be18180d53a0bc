"""Small helpers shared by the pythonfmu slaves of this project (bundled into every FMU's resources).

Nothing here knows about railways: it adds units to pythonfmu's variables and registers indexed families
of variables (``cp[i].x``) with getters/setters into numpy arrays, so a slave stays a list of declarations
plus one call into its component library per step.

Kept free of project imports: the file is copied verbatim into each FMU next to the slave module, and all
FMUs loaded in one process share one Python interpreter (the first imported copy wins), so it must stay
backward compatible.
"""
from __future__ import annotations

from pythonfmu import Fmi2Causality, Fmi2Variability
from pythonfmu.enums import Fmi2Initial
from pythonfmu.variables import Boolean, Integer, Real

__all__ = ["RealU", "add_real", "add_int", "add_bool", "add_real_family"]


class RealU(Real):
    """A pythonfmu Real with an SI ``unit`` attribute (pythonfmu itself writes none)."""

    def __init__(self, name, unit=None, **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self):
        node = super().to_xml()
        if self.unit:
            node.find("Real").set("unit", self.unit)
        return node


_CAUS = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}


def _kind(causality, variability):
    caus = _CAUS[causality]
    if variability is None:
        variability = "fixed" if causality == "parameter" else "continuous"
    var = getattr(Fmi2Variability, variability)
    initial = None
    if causality == "parameter" or causality == "input":
        initial = None  # FMI default for these is exact
    return caus, var, initial


def add_real(slave, name, causality, unit, description, getter, setter=None, variability=None, start=None):
    """Register one Real variable with a unit and a description."""
    caus, var, initial = _kind(causality, variability)
    kw = dict(causality=caus, variability=var, description=description, getter=getter, setter=setter)
    if initial is not None:
        kw["initial"] = initial
    if start is not None:
        kw["start"] = start
    slave.register_variable(RealU(name, unit=unit, **kw), nested=False)


def add_int(slave, name, causality, description, getter, setter=None, variability=None):
    caus, var, _ = _kind(causality, variability)
    slave.register_variable(
        Integer(name, causality=caus, variability=var, description=description, getter=getter, setter=setter),
        nested=False,
    )


def add_bool(slave, name, causality, description, getter, setter=None, variability=None):
    caus, var, _ = _kind(causality, variability)
    slave.register_variable(
        Boolean(name, causality=caus, variability=var, description=description, getter=getter, setter=setter),
        nested=False,
    )


def add_real_family(slave, pattern, count, causality, unit, description, array, column=None,
                    on_set=None, first_index=1, variability=None):
    """Register ``pattern.format(i)`` for i = first_index.. as views into ``array`` (row i-1, optional column).

    ``array`` is read at get time (``array()`` if callable, so the slave may replace the array); with
    ``causality="input"`` the setter writes into it and calls ``on_set(row)`` if given.
    """
    get_arr = array if callable(array) else (lambda: array)
    for row in range(count):
        name = pattern.format(row + first_index)
        if column is None:
            getter = (lambda r=row: float(get_arr()[r]))
        else:
            getter = (lambda r=row, c=column: float(get_arr()[r, c]))
        setter = None
        if causality in ("input", "parameter"):
            def setter(value, r=row, c=column):
                a = get_arr()
                if c is None:
                    a[r] = value
                else:
                    a[r, c] = value
                if on_set is not None:
                    on_set(r)
        add_real(slave, name, causality, unit, description.format(row + first_index), getter, setter,
                 variability=variability)


class FastReals:
    """Vectorised Real I/O for a pythonfmu slave with hundreds of signals.

    pythonfmu's get_real/set_real call one Python getter/setter per variable; with ~1000 wall signals that
    costs more than the master itself. A slave registers its output families into one float64 buffer
    (``out``) that it refreshes after each step, and its inputs into another (``inp``); ``get_real`` and
    ``set_real`` then move whole lists with one numpy take/put. Parameters keep pythonfmu's per-variable
    getters/setters. Each input slot remembers whether the importer ever set it (``inp_set``).
    """

    def __init__(self):
        self.out_names: list[str] = []
        self.inp_names: list[str] = []
        self._out_vr: list[int] = []
        self._inp_vr: list[int] = []
        self.out = None
        self.inp = None
        self.inp_set = None
        self._vr_out = None
        self._vr_inp = None
        self.on_input = None
        self._out_memo: list = []      # FastReals._lookup entries of the lists read last
        self._inp_memo: list = []      # ... and of the lists set last

    def output(self, slave, name, unit, description) -> int:
        pos = len(self.out_names)
        self.out_names.append(name)
        add_real(slave, name, "output", unit, description, getter=lambda p=pos: float(self.out[p]))
        self._out_vr.append(len(slave.vars) - 1)
        return pos

    def output_family(self, slave, pattern, count, unit, description) -> slice:
        start = len(self.out_names)
        for i in range(1, count + 1):
            self.output(slave, pattern.format(i), unit, description.format(i))
        return slice(start, start + count)

    def input(self, slave, name, unit, description, start=0.0) -> int:
        pos = len(self.inp_names)
        self.inp_names.append(name)

        def setter(v, p=pos):
            self.inp[p] = v
            self.inp_set[p] = True

        add_real(slave, name, "input", unit, description, getter=lambda p=pos: float(self.inp[p]), setter=setter,
                 start=start)
        self._inp_vr.append(len(slave.vars) - 1)
        return pos

    def finalize(self, n_vars: int) -> None:
        import numpy as np

        self.out = np.zeros(len(self.out_names))
        self.inp = np.zeros(len(self.inp_names))
        self.inp_set = np.zeros(len(self.inp_names), dtype=bool)
        self._vr_out = np.full(n_vars, -1, dtype=np.intp)
        self._vr_out[self._out_vr] = np.arange(len(self._out_vr))
        self._vr_inp = np.full(n_vars, -1, dtype=np.intp)
        self._vr_inp[self._inp_vr] = np.arange(len(self._inp_vr))

    def snapshot(self) -> dict:
        """Copies of the I/O buffers, for fmi2GetFMUstate."""
        return {"inp": self.inp.copy(), "inp_set": self.inp_set.copy(), "out": self.out.copy()}

    def restore(self, snap: dict) -> None:
        """Back to a :meth:`snapshot` (fmi2SetFMUstate)."""
        self.inp[:] = snap["inp"]
        self.inp_set[:] = snap["inp_set"]
        self.out[:] = snap["out"]

    MEMO_LISTS = 4       # distinct value-reference lists remembered per direction (a master sends a few fixed ones)

    @staticmethod
    def _lookup(memo: list, table, vrs) -> list:
        """[vrs, positions in table (-1: not registered), all registered, aux] for the list vrs. A master sends
        the same few lists every step (one per logging period): the last MEMO_LISTS of them are kept, and
        comparing two lists of ints costs less than indexing with one. ``aux``: a slot for the caller."""
        is_list = type(vrs) is list
        if is_list:
            n = len(vrs)
            for entry in memo:
                if len(entry[0]) == n and entry[0] == vrs:
                    return entry
        pos = table[vrs]
        entry = [list(vrs) if is_list else [], pos, bool((pos >= 0).all()), None]
        if is_list:
            memo.insert(0, entry)
            del memo[FastReals.MEMO_LISTS:]
        return entry

    def read_entry(self, vrs) -> list:
        """The output entry (`_lookup`) of vrs."""
        return self._lookup(self._out_memo, self._vr_out, vrs)

    def positions(self, vrs):
        """Positions of ``vrs`` in ``out`` (-1 for variables that are not registered outputs); the same array
        object for the same list while it is remembered."""
        return self.read_entry(vrs)[1]

    def get(self, vrs):
        """Values for ``vrs`` if all are registered outputs, else None (use the slow path)."""
        return self.values(self.read_entry(vrs))

    def values(self, entry):
        """The values of a `read_entry` if all are registered outputs, else None."""
        return self.out[entry[1]].tolist() if entry[2] else None

    def set(self, vrs, values) -> bool:
        _, pos, ok, _ = self._lookup(self._inp_memo, self._vr_inp, vrs)
        if ok:
            self.inp[pos] = values
            self.inp_set[pos] = True
        return ok


def report_errors(method):
    """Decorator for slave methods: an exception is logged with the last frames of its traceback
    (fmi2Error category) before pythonfmu turns it into fmi2Fatal, so the importer sees where it happened."""
    import functools
    import traceback

    from pythonfmu.enums import Fmi2Status

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except Exception as exc:
            frames = traceback.extract_tb(exc.__traceback__)[-3:]
            where = "; ".join(f"{f.filename.rsplit('/', 1)[-1]}:{f.lineno} in {f.name}" for f in frames)
            self.log(f"{type(exc).__name__}: {exc} (at {where})", status=Fmi2Status.error)
            raise

    return wrapper
