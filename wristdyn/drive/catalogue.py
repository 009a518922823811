"""Catalogue rows of the thesis's motors, and the ready drive data sets built from them.

The rows are kept in catalogue units exactly as printed, with their table line and where
they are printed in the thesis, and are converted to SI through :mod:`wristdyn.units`
only. ``printed_si`` is the SI column the catalogue prints beside the value (tests check
every conversion against it).

Data sets (every field cites its row):

* :data:`PITTMAN_14X02_12V` — the 14X02 motor, 12.0 V winding (thesis appendix III);
  :data:`PITTMAN_GM14602D261` — that motor on the 65.5:1 gearbox (default, see below),
  :data:`PITTMAN_GM14602D261_75` — the same on the 75:1 ratio the thesis text states.
* :data:`PITTMAN_LOCOG_6X12` — the LO-COG 6X12 motor only (thesis appendix IV, table
  5.3.1); the thesis does not say which gearhead (4:1-107:1) was used:
  :func:`locog_6x12_gearmotor` builds one for a chosen ratio.
* :data:`FEEDBACK_MS150_MOTOR` / :data:`FEEDBACK_MS150` — the MS150 motor of the
  observer bench (thesis 2.3, table 2.2.2), direct drive as modelled in thesis eq. 9;
  :data:`MS150_DISC_INERTIA` is its brake disc (a load, not part of the motor).

Gear ratio of the GM14602D261 (DESIGN.md, known inconsistencies): the thesis text says
75:1 (thesis 3.3, 3.5 fig. 3.5.3) but its own data sheet (appendix III) lists 5.9, 19.7
and 65.5:1 (65.5 starred, "contact factory for higher ratios"), and the 66 % efficiency
(line 4) belongs to 65.5:1. The printed gearmotor no-load speeds (lines 16-17) equal the
motor no-load speed (line 21) over the ratio for all three columns (4087/65.5 = 62.4 rpm vs
62.1 printed), while 75:1 would give 54.5 rpm (-12 %). 65.5:1 is the default; 75:1 is kept
as :data:`PITTMAN_GM14602D261_75` (efficiency of line 4 assumed for it).

Thesis table 3.5.1 vs the catalogue (14X02, 12 V): Kt 27.5e-3, J 1.62e-5, R 0.45 agree;
Ke is printed 27.3e-3 V s/rad (catalogue line 35: 2.88 V/krpm = 27.5e-3), L 5.5e-3 (line
37: 0.63 mH, and L/R = 1.4 ms matches the time constant of line 24) and b 1e-4 (line 26:
1.15e-5 N m s/rad). The catalogue values are used.

Motor-level lines 19, 20, 24, 25, 27 of appendix III are computed for the 24 V winding
(their chart is labelled "24V Winding"): e.g. K_D (line 27) 1.75e-3 = Kt²/R + D with the
24 V lines 34-36 (1.77e-3), not with the 12 V ones (1.70e-3); T_PK (line 19) 107 oz-in =
Kt I_P of the 24 V winding (7.80 x 13.9 = 108 oz-in) while the 12 V winding gives
3.90 x 26.4 = 103 oz-in (-3.8 %). The 12 V data set therefore uses lines 33-39 for the
winding and only the winding-independent motor lines (22 friction, 23 inertia, 26 damping).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from decimal import Decimal
from types import MappingProxyType

from wristdyn import units
from wristdyn.drive.gearbox import Gearbox
from wristdyn.drive.gearmotor import GearMotor
from wristdyn.drive.motor import DCMotor
from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.params import sourced


def _si(x: float) -> float:
    """Identity, for rows already printed in SI."""
    return x


@dataclass(frozen=True)
class CatalogueRow:
    """One printed catalogue value.

    catalogue: which table, e.g. ``"Pittman 14X02"``
    line: the table's line number (0 for tables without line numbers)
    page: where it is printed in the thesis (appendix and table)
    column: the table column (winding, ratio, model), "" if single
    parameter: the printed parameter name
    printed: the value as printed, in catalogue units (string, keeps its digits)
    unit: catalogue unit as printed
    printed_si: the SI value printed beside it (string), or None if none is printed
    si_unit: SI unit of :attr:`si`
    convert: the :mod:`wristdyn.units` function from catalogue unit to SI
    """

    catalogue: str
    line: int
    page: str
    column: str
    parameter: str
    printed: str
    unit: str
    printed_si: str | None
    si_unit: str
    convert: Callable[[float], float]

    @property
    def value(self) -> float:
        """The printed value, in catalogue units [unit]."""
        return float(self.printed)

    @property
    def si(self) -> float:
        """The printed value converted to SI [si_unit]."""
        return self.convert(self.value)

    @property
    def cite(self) -> str:
        """Citation, e.g. ``"Pittman 14X02 line 35 (12.0 V): 2.88 V/krpm, printed 27.5e-3"``."""
        col = f" ({self.column})" if self.column else ""
        where = f" line {self.line}" if self.line else ""
        printed_si = f", printed {self.printed_si} {self.si_unit}" if self.printed_si else ""
        return (
            f"{self.catalogue}{where}{col}: {self.parameter} {self.printed} {self.unit}"
            f"{printed_si} [{self.page}]"
        )


def printed_precision(text: str) -> float:
    """Half a unit of the last printed digit of ``text``, relative to its value [1].

    text: a number as printed, e.g. ``"27.5e-3"`` (-> 0.05e-3/27.5e-3 = 1.8e-3).
    """
    d = Decimal(text)
    exponent = d.as_tuple().exponent
    if not isinstance(exponent, int):
        raise ParameterError(f"printed_precision: not a finite number: {text!r}")
    return float(Decimal(5).scaleb(exponent - 1) / abs(d))


Row = tuple[str, int, str, str, str, str, str | None, str, Callable[[float], float]]
"""(key, line, column, parameter, printed, unit, printed_si, si_unit, convert)"""


def _table(catalogue: str, page: str, rows: list[Row]) -> Mapping[str, CatalogueRow]:
    """Rows of one printed table, keyed by their first element."""
    out = {r[0]: CatalogueRow(catalogue, r[1], page, *r[2:]) for r in rows}
    if len(out) != len(rows):
        raise ParameterError(f"{catalogue}: duplicate row keys in {page}")
    return MappingProxyType(out)


def _rows(rows: list[CatalogueRow], keys: list[str]) -> Mapping[str, CatalogueRow]:
    return MappingProxyType(dict(zip(keys, rows, strict=True)))


_OZIN = units.ozin2nm
_RPM = units.rpm2rads
_PCT = units.percent2fraction
_OZ = units.oz2kg
_IN = units.inch2m
_MS = units.ms2s
_J = units.ozins2_2kgm2
_D = units.ozin_per_krpm2nms
_KM = units.ozin_per_sqrtw2nm_per_sqrtw

# --- Pittman GM14602D261: 14X02 motor (thesis appendix III) ------------------------------

_P14 = "Pittman 14X02"

# fmt: off
#: Gearmotor rows (gearbox and gearmotor no-load speeds), keyed ``name@ratio``.
PITTMAN_GEARBOX_ROWS: Mapping[str, CatalogueRow] = _table(
    _P14, "thesis appendix III, Gearmotor Data table", [
        ("max_load@65.5", 1, "65.5:1", "max load, standard gears",
         "175", "oz-in", "1.24", "N m", _OZIN),
        ("max_load_high_torque@65.5", 2, "65.5:1", "max load, high-torque gears",
         "300", "oz-in", "2.12", "N m", _OZIN),
        ("efficiency@5.9", 4, "5.9:1", "gearbox efficiency", "81", "%", None, "1", _PCT),
        ("efficiency@19.7", 4, "19.7:1", "gearbox efficiency", "73", "%", None, "1", _PCT),
        ("efficiency@65.5", 4, "65.5:1", "gearbox efficiency", "66", "%", None, "1", _PCT),
        ("mass@65.5", 5, "65.5:1", "gearbox mass", "6.62", "oz", "187.7e-3", "kg", _OZ),
        ("length@65.5", 6, "65.5:1", "gearbox length", "1.373", "in", "34.87e-3", "m", _IN),
        ("no_load_speed_14X01@5.9", 16, "GM14901, 5.9:1", "no-load speed",
         "713", "rpm", "75", "rad/s", _RPM),
        ("no_load_speed_14X01@19.7", 16, "GM14901, 19.7:1", "no-load speed",
         "214", "rpm", "22", "rad/s", _RPM),
        ("no_load_speed_14X01@65.5", 16, "GM14901, 65.5:1", "no-load speed",
         "64.2", "rpm", "7", "rad/s", _RPM),
        ("no_load_speed_14X02@5.9", 17, "GM14902, 5.9:1", "no-load speed",
         "690", "rpm", "72", "rad/s", _RPM),
        ("no_load_speed_14X02@19.7", 17, "GM14902, 19.7:1", "no-load speed",
         "207", "rpm", "22", "rad/s", _RPM),
        ("no_load_speed_14X02@65.5", 17, "GM14902, 65.5:1", "no-load speed",
         "62.1", "rpm", "6", "rad/s", _RPM),
    ],
)

#: Motor rows of the 14X02 column (motor-level lines; see the module docstring).
PITTMAN_14X02_MOTOR_ROWS: Mapping[str, CatalogueRow] = _table(
    _P14, "thesis appendix III, Motor Data table, 14X02 column", [
        ("continuous_torque", 18, "", "continuous torque",
         "14.0", "oz-in", "98.9e-3", "N m", _OZIN),
        ("peak_torque", 19, "", "peak torque (stall)", "107", "oz-in", ".76", "N m", _OZIN),
        ("motor_constant", 20, "", "motor constant",
         "5.93", "oz-in/sqrt(W)", "41.9e-3", "N m/sqrt(W)", _KM),
        ("no_load_speed", 21, "", "no-load speed", "4087", "rpm", "428", "rad/s", _RPM),
        ("friction", 22, "", "friction torque", "1.20", "oz-in", "8.5e-3", "N m", _OZIN),
        ("inertia", 23, "", "rotor inertia", "2.3e-3", "oz-in-s^2", "1.62e-5", "kg m^2", _J),
        ("tau_e", 24, "", "electrical time constant", "1.47", "ms", None, "s", _MS),
        ("tau_m", 25, "", "mechanical time constant", "9.26", "ms", None, "s", _MS),
        ("viscous", 26, "", "viscous damping, infinite source impedance",
         "0.17", "oz-in/krpm", "1.15e-5", "N m s/rad", _D),
        ("damping_zero_impedance", 27, "", "viscous damping, zero source impedance",
         "26.0", "oz-in/krpm", "1.75e-3", "N m s/rad", _D),
        ("mass", 31, "", "motor mass", "26.0", "oz", "737.1e-3", "kg", _OZ),
    ],
)
# fmt: on


def _winding(
    volts: str, kt: str, kt_si: str, ke: str, ke_si: str, r: str, l_mh: str, i_nl: str, i_pk: str
) -> Mapping[str, CatalogueRow]:
    col = f"{volts} V winding"
    # fmt: off
    return _table(_P14, "thesis appendix III, GM14X02 Winding Data table", [
        ("voltage", 33, col, "reference voltage", volts, "V", None, "V", _si),
        ("Kt", 34, col, "torque constant", kt, "oz-in/A", kt_si, "N m/A",
         units.ozin_per_a2nm_per_a),
        ("Ke", 35, col, "back-emf constant", ke, "V/krpm", ke_si, "V s/rad", units.v_per_krpm2vs),
        ("R", 36, col, "resistance", r, "ohm", None, "ohm", _si),
        ("L", 37, col, "inductance", l_mh, "mH", None, "H", units.mh2h),
        ("no_load_current", 38, col, "no-load current", i_nl, "A", None, "A", _si),
        ("peak_current", 39, col, "peak current (stall)", i_pk, "A", None, "A", _si),
    ])
    # fmt: on


#: Winding rows of the GM14X02, 12.0 V column (lines 33-39).
PITTMAN_14X02_12V_ROWS = _winding(
    "12.0", "3.90", "27.5e-3", "2.88", "27.5e-3", "0.45", "0.63", "0.49", "26.4"
)
#: Winding rows of the GM14X02, 24.0 V column (lines 33-39), for the cross-checks.
PITTMAN_14X02_24V_ROWS = _winding(
    "24.0", "7.80", "55.1e-3", "5.77", "55.1e-3", "1.73", "2.54", "0.24", "13.9"
)

# --- Pittman LO-COG 6X12 (thesis appendix IV) --------------------------------------------

# fmt: off
#: Motor rows of the LO-COG 6X12 (appendix IV; no winding table is printed).
PITTMAN_LOCOG_6X12_ROWS: Mapping[str, CatalogueRow] = _table(
    "Pittman LO-COG 6X12", "thesis appendix IV, Series 6000 Motor Data table, 6X12 column", [
        ("continuous_torque", 1, "", "continuous torque (max.)",
         "0.80", "oz-in", "5.65e-3", "N m", _OZIN),
        ("peak_torque", 2, "", "peak torque (stall)", "2.70", "oz-in", "1.91e-2", "N m", _OZIN),
        ("friction", 3, "", "friction torque", "0.13", "oz-in", "9.18e-4", "N m", _OZIN),
        ("no_load_speed", 4, "", "no-load speed", "8260", "rpm", "865", "rad/s", _RPM),
        ("inertia", 5, "", "rotor inertia", "7.3e-5", "oz-in-s^2", "5.15e-7", "kg m^2", _J),
        ("tau_e", 6, "", "electrical time constant", "0.52", "ms", None, "s", _MS),
        ("tau_m", 7, "", "mechanical time constant", "23.4", "ms", None, "s", _MS),
        ("viscous", 8, "", "viscous damping, infinite source impedance",
         "0.0072", "oz-in/krpm", "4.85e-7", "N m s/rad", _D),
        ("damping_zero_impedance", 9, "", "damping constant, zero source impedance",
         ".327", "oz-in/krpm", "2.2e-5", "N m s/rad", _D),
        ("mass", 13, "", "motor mass", "1.50", "oz", "42.52e-3", "kg", _OZ),
        ("motor_constant", 14, "", "motor constant",
         "0.66", "oz-in/sqrt(W)", "4.66e-3", "N m/sqrt(W)", _KM),
        ("length", 15, "", "motor length", "1.256", "in", "31.90e-3", "m", _IN),
    ],
)
# fmt: on


# --- thesis tables printed in SI ----------------------------------------------------------


def _thesis(
    table: str, section: str, parameter: str, printed: str, si_unit: str, unit: str | None = None
) -> CatalogueRow:
    return CatalogueRow(
        f"thesis table {table}",
        0,
        f"thesis {section}",
        "",
        parameter,
        printed,
        unit or si_unit,
        None,
        si_unit,
        _si,
    )


#: Thesis table 3.5.1 ("taken from the PITTMAN DC catalogue", thesis 3.5).
THESIS_TABLE_3_5_1: Mapping[str, CatalogueRow] = _rows(
    [
        _thesis("3.5.1", "3.5", "torque constant K_t", "27.5e-3", "N m/A"),
        _thesis("3.5.1", "3.5", "electrical constant K_e", "27.3e-3", "V s/rad"),
        _thesis("3.5.1", "3.5", "moment of inertia J", "1.62e-5", "kg m^2", "kg/m^2 (sic)"),
        _thesis("3.5.1", "3.5", "armature resistance R", "0.45", "ohm"),
        _thesis("3.5.1", "3.5", "armature inductance L", "5.5e-3", "H", "(no unit printed)"),
        _thesis("3.5.1", "3.5", "viscous friction of motor b", ".0001", "N m s/rad", "(none)"),
    ],
    ["Kt", "Ke", "J", "R", "L", "b"],
)

#: Thesis table 5.3.1 (LO-COG 6X12, "appendix IV", thesis 5.3).
THESIS_TABLE_5_3_1: Mapping[str, CatalogueRow] = _rows(
    [
        _thesis("5.3.1", "5.3", "torque constant K_t", "0.013", "N m/A"),
        _thesis("5.3.1", "5.3", "electrical constant K_e", "0.013", "V s/rad"),
        _thesis("5.3.1", "5.3", "moment of inertia J", "5.15e-7", "kg m^2", "kg/m^2 (sic)"),
        _thesis("5.3.1", "5.3", "armature resistance R", "7.75", "ohm"),
        _thesis("5.3.1", "5.3", "armature inductance L", "4.05e-3", "H", "(no unit printed)"),
        _thesis("5.3.1", "5.3", "viscous friction of motor b", "4.85e-7", "N m s/rad"),
    ],
    ["Kt", "Ke", "J", "R", "L", "b"],
)

#: Thesis table 2.2.2 (Feedback MS150, thesis 2.3; its appendix V did not survive).
THESIS_TABLE_2_2_2: Mapping[str, CatalogueRow] = _rows(
    [
        _thesis("2.2.2", "2.3", "moment of inertia of unloaded motor/tach J_m", "30e-6", "kg m^2"),
        _thesis("2.2.2", "2.3", "moment of inertia of disc J_d", "412e-6", "kg m^2"),
        _thesis(
            "2.2.2", "2.3", "back emf constant of motor K_2", "60e-3", "V s/rad", "rad^-1 (sic)"
        ),
        _thesis(
            "2.2.2",
            "2.3",
            "effective back emf constant of motor",
            "100e-3",
            "V s/rad",
            "rad^-1 (sic)",
        ),
        _thesis("2.2.2", "2.3", "motor armature resistance R", "3.2", "ohm"),
        _thesis("2.2.2", "2.3", "torque constant of motor K_1", "17e-3", "N m/A"),
    ],
    ["J_m", "J_d", "K2", "Ke_effective", "R", "K1"],
)

#: Every Pittman catalogue row (the conversion test takes those that print an SI column).
ALL_ROWS: tuple[CatalogueRow, ...] = (
    *PITTMAN_GEARBOX_ROWS.values(),
    *PITTMAN_14X02_MOTOR_ROWS.values(),
    *PITTMAN_14X02_12V_ROWS.values(),
    *PITTMAN_14X02_24V_ROWS.values(),
    *PITTMAN_LOCOG_6X12_ROWS.values(),
)

# --- data sets ------------------------------------------------------------------------------

_W = PITTMAN_14X02_12V_ROWS
_M = PITTMAN_14X02_MOTOR_ROWS
_G = PITTMAN_GEARBOX_ROWS


@dataclass(frozen=True)
class Pittman14X02Motor12V(DCMotor):
    """Pittman 14X02 motor, 12.0 V winding (thesis appendix III, table 3.5.1)."""

    name: str = sourced("Pittman 14X02, 12 V winding", "1", "thesis 3.3, appendix III")
    Kt: float = sourced(_W["Kt"].si, "N m/A", _W["Kt"].cite + "; thesis table 3.5.1 agrees")
    Ke: float = sourced(
        _W["Ke"].si,
        "V s/rad",
        _W["Ke"].cite + "; thesis table 3.5.1 prints 27.3e-3 (discrepancy, catalogue used)",
    )
    R: float = sourced(_W["R"].si, "ohm", _W["R"].cite + "; thesis table 3.5.1 agrees")
    L: float = sourced(
        _W["L"].si,
        "H",
        _W["L"].cite + "; thesis table 3.5.1 prints 5.5e-3 (discrepancy, catalogue used: L/R ="
        " 1.4 ms is near line 24's 1.47 ms, computed for the 24 V winding, 2.54 mH/1.73 ohm;"
        " 5.5 mH would give 12 ms)",
    )
    J_rotor: float = sourced(
        _M["inertia"].si, "kg m^2", _M["inertia"].cite + "; thesis table 3.5.1 agrees"
    )
    coulomb: float = sourced(_M["friction"].si, "N m", _M["friction"].cite)
    viscous: float = sourced(
        _M["viscous"].si,
        "N m s/rad",
        _M["viscous"].cite + "; thesis table 3.5.1 prints b = .0001 (catalogue used)",
    )
    rated_voltage: float = sourced(_W["voltage"].si, "V", _W["voltage"].cite)
    source: str = sourced("Pittman catalogue, thesis appendix III", "1", "thesis appendix III")


@dataclass(frozen=True)
class Pittman14XGearbox65(Gearbox):
    """Pittman 14X-series gearbox, 65.5:1 (thesis appendix III, lines 4 and 16-17)."""

    ratio: float = sourced(
        65.5, "1", "Pittman 14X02 Gearmotor Data header, 65.5:1* column [thesis appendix III]"
    )
    efficiency: float = sourced(_G["efficiency@65.5"].si, "1", _G["efficiency@65.5"].cite)
    backdrive_efficiency: float | None = sourced(
        None, "1", "assumption: not printed; the forward efficiency (line 4) is used both ways"
    )
    name: str = sourced("Pittman 65.5:1", "1", "thesis appendix III")
    source: str = sourced(
        "catalogue ratio, chosen over the thesis text's 75:1 (see wristdyn.drive.catalogue)",
        "1",
        "DESIGN.md known inconsistencies",
    )


@dataclass(frozen=True)
class Pittman14XGearbox75(Gearbox):
    """The 75:1 reduction the thesis text states (thesis 3.3, 3.5), not in the catalogue."""

    ratio: float = sourced(75.0, "1", "thesis 3.3 and 3.5 fig. 3.5.3: 'gear reduction (75:1)'")
    efficiency: float = sourced(
        _G["efficiency@65.5"].si,
        "1",
        "assumption: 75:1 is not in the catalogue; efficiency of the 65.5:1 box, "
        + _G["efficiency@65.5"].cite,
    )
    backdrive_efficiency: float | None = sourced(
        None, "1", "assumption: the forward efficiency is used both ways"
    )
    name: str = sourced("Pittman 75:1 (thesis text)", "1", "thesis 3.3")
    source: str = sourced("thesis text ratio, not the default", "1", "thesis 3.3")


_MOTOR_14X02 = Pittman14X02Motor12V()
_BOX_65 = Pittman14XGearbox65()
_BOX_75 = Pittman14XGearbox75()


@dataclass(frozen=True)
class PittmanGM14602D261(GearMotor):
    """Pittman GM14602D261: 14X02 motor (12 V winding) on the 65.5:1 gearbox, ±10 V."""

    motor: DCMotor = sourced(_MOTOR_14X02, "-", "thesis 3.3, appendix III")  # noqa: RUF009 (frozen, immutable)
    gearbox: Gearbox = sourced(_BOX_65, "-", "thesis appendix III")  # noqa: RUF009 (frozen, immutable)
    voltage_limit: float = sourced(10.0, "V", "thesis 3.4: saturation block, +-10 V")


@dataclass(frozen=True)
class PittmanGM14602D261At75(GearMotor):
    """The GM14602D261 with the thesis text's 75:1 ratio (alternative, not the default)."""

    motor: DCMotor = sourced(_MOTOR_14X02, "-", "thesis 3.3, appendix III")  # noqa: RUF009 (frozen, immutable)
    gearbox: Gearbox = sourced(_BOX_75, "-", "thesis 3.3")  # noqa: RUF009 (frozen, immutable)
    voltage_limit: float = sourced(10.0, "V", "thesis 3.4: saturation block, +-10 V")


_L = PITTMAN_LOCOG_6X12_ROWS
_T5 = THESIS_TABLE_5_3_1


@dataclass(frozen=True)
class PittmanLOCOG6X12(DCMotor):
    """Pittman LO-COG 6X12 motor (thesis 5.3 table 5.3.1, appendix IV).

    The appendix prints no winding table, so Kt, Ke, R and L come from thesis table 5.3.1;
    they reproduce the appendix's winding-derived lines: τ_E = L/R = 0.52 ms (line 6),
    K_M = Kt/√R = 4.67e-3 (line 14), K_D = Kt²/R + D = 2.23e-5 (line 9),
    τ_M = J R/Kt² = 23.6 ms (line 7).
    """

    name: str = sourced("Pittman LO-COG 6X12", "1", "thesis 5.3, appendix IV")
    Kt: float = sourced(_T5["Kt"].si, "N m/A", _T5["Kt"].cite)
    Ke: float = sourced(_T5["Ke"].si, "V s/rad", _T5["Ke"].cite)
    R: float = sourced(_T5["R"].si, "ohm", _T5["R"].cite)
    L: float = sourced(_T5["L"].si, "H", _T5["L"].cite + "; L/R = 0.52 ms = appendix IV line 6")
    J_rotor: float = sourced(
        _L["inertia"].si, "kg m^2", _L["inertia"].cite + "; thesis table 5.3.1 agrees"
    )
    coulomb: float = sourced(_L["friction"].si, "N m", _L["friction"].cite)
    viscous: float = sourced(
        _L["viscous"].si, "N m s/rad", _L["viscous"].cite + "; thesis table 5.3.1 agrees"
    )
    rated_voltage: float = sourced(
        12.0,
        "V",
        "assumption: the winding's reference voltage is not printed; with table 5.3.1 "
        "Kt, Ke, R and lines 3, 8 the no-load speed of line 4 (8260 rpm) needs 12.04 V",
    )
    source: str = sourced("thesis table 5.3.1 and appendix IV", "1", "thesis 5.3")


#: LO-COG gearhead ratios offered (thesis 5.3) [1]
LOCOG_RATIO_RANGE = (4.0, 107.0)


def locog_6x12_gearmotor(
    ratio: float,
    efficiency: float,
    *,
    voltage_limit: float = 10.0,
    source: str = "assumption: gearhead chosen by the rig",
) -> GearMotor:
    """The LO-COG 6X12 on a gearhead of the given ratio.

    ratio: gearhead reduction [1], within the 4:1-107:1 range the thesis cites (5.3)
    efficiency: gearhead efficiency in (0, 1] [1] (not printed in the thesis: the caller
        states it, with ``source``)
    voltage_limit: saturation [V] (default the ±10 V of the thesis's DAQ, thesis 3.4)
    source: provenance of ratio and efficiency, stored in the gearbox
    Returns a :class:`GearMotor`.
    """
    lo, hi = LOCOG_RATIO_RANGE
    if not lo <= ratio <= hi:
        raise ParameterError(
            f"locog_6x12_gearmotor: ratio must be within the LO-COG gearheads "
            f"[{lo:g}, {hi:g}] (thesis 5.3), got {ratio!r}"
        )
    box = Gearbox(ratio=ratio, efficiency=efficiency, name=f"LO-COG {ratio:g}:1", source=source)
    return GearMotor(motor=PittmanLOCOG6X12(), gearbox=box, voltage_limit=voltage_limit)


_T2 = THESIS_TABLE_2_2_2


@dataclass(frozen=True)
class FeedbackMS150Motor(DCMotor):
    """Feedback Instruments MS150 motor-tacho unit MT150F (thesis 2.2-2.3, table 2.2.2).

    Ke is the "effective" back-emf constant 100e-3: with it K1 Ke/(J R) = 1.202 is the
    |α| = 1.2 the thesis prints (eq. 28), although eq. 28 writes K2 = 60e-3 (which gives
    0.721). Ke > Kt: the power balance books the difference as the conversion term, an
    effective damping lumped into the back-emf. :func:`feedback_ms150_motor` builds the
    K2 = 60e-3 variant.
    """

    name: str = sourced("Feedback MS150 (MT150F)", "1", "thesis 2.2")
    Kt: float = sourced(_T2["K1"].si, "N m/A", _T2["K1"].cite)
    Ke: float = sourced(
        _T2["Ke_effective"].si,
        "V s/rad",
        _T2["Ke_effective"].cite + "; reproduces the printed |alpha| = 1.2 of eq. 28 "
        "(K2 = 60e-3 of the same table gives 0.721)",
    )
    R: float = sourced(_T2["R"].si, "ohm", _T2["R"].cite)
    L: float = sourced(0.0, "H", "thesis 2.3 eq. 6: inductance negligible, L = 0")
    J_rotor: float = sourced(_T2["J_m"].si, "kg m^2", _T2["J_m"].cite)
    coulomb: float = sourced(
        0.0,
        "N m",
        "assumption: not printed; thesis 2.5 estimates only a friction feedforward "
        "coefficient (.0004, controller units)",
    )
    viscous: float = sourced(0.0, "N m s/rad", "assumption: not printed (thesis 2.3 eq. 9)")
    rated_voltage: float = sourced(
        10.0, "V", "assumption: not printed; +-10 V output range of the PCI-6024E DAQ (2.2)"
    )
    source: str = sourced("thesis table 2.2.2", "1", "thesis 2.3")


#: MS150 brake disc on the motor shaft, a load [kg m²] (thesis table 2.2.2).
MS150_DISC_INERTIA: float = _T2["J_d"].si


def feedback_ms150_motor(back_emf: str = "effective") -> DCMotor:
    """The MS150 motor with the chosen back-emf constant of table 2.2.2.

    back_emf: ``"effective"`` (100e-3 V s/rad, the default data set) or ``"K2"``
        (60e-3 V s/rad, the value written in thesis eq. 28)
    """
    choices = {"effective": _T2["Ke_effective"], "K2": _T2["K2"]}
    if back_emf not in choices:
        raise UnknownNameError(
            f"feedback_ms150_motor: unknown back_emf {back_emf!r}; valid: {', '.join(choices)}"
        )
    if back_emf == "effective":
        return FeedbackMS150Motor()
    return FeedbackMS150Motor().plain_copy(
        name="Feedback MS150 (MT150F), K2 back-emf",
        Ke=choices[back_emf].si,
        source="thesis table 2.2.2 with Ke = K2 = 60e-3 V s/rad (thesis 2.3 eq. 28)",
    )


@dataclass(frozen=True)
class DirectDrive(Gearbox):
    """No gearbox: the thesis ch. 2 model acts on the motor shaft (eq. 9)."""

    ratio: float = sourced(1.0, "1", "thesis 2.3 eq. 9: the model is on the motor shaft")
    efficiency: float = sourced(1.0, "1", "thesis 2.3 eq. 9: no transmission")
    backdrive_efficiency: float | None = sourced(None, "1", "None: same as efficiency")
    name: str = sourced("direct drive", "1", "thesis 2.3")
    source: str = sourced("thesis 2.3", "1", "thesis 2.3")


_MS150_MOTOR = FeedbackMS150Motor()
_DIRECT = DirectDrive()


@dataclass(frozen=True)
class FeedbackMS150(GearMotor):
    """The MS150 motor in direct drive with a ±10 V limit (thesis 2.2-2.3)."""

    motor: DCMotor = sourced(_MS150_MOTOR, "-", "thesis 2.3 table 2.2.2")  # noqa: RUF009 (frozen, immutable)
    gearbox: Gearbox = sourced(_DIRECT, "-", "thesis 2.3")  # noqa: RUF009 (frozen, immutable)
    voltage_limit: float = sourced(
        10.0, "V", "assumption: +-10 V output range of the PCI-6024E DAQ (thesis 2.2)"
    )


PITTMAN_14X02_12V: DCMotor = Pittman14X02Motor12V()
PITTMAN_GM14602D261: GearMotor = PittmanGM14602D261()
PITTMAN_GM14602D261_75: GearMotor = PittmanGM14602D261At75()
PITTMAN_LOCOG_6X12: DCMotor = PittmanLOCOG6X12()
FEEDBACK_MS150_MOTOR: DCMotor = FeedbackMS150Motor()
FEEDBACK_MS150: GearMotor = FeedbackMS150()
