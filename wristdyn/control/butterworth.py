"""Digital Butterworth low-pass on the tachogenerator signal (thesis 3.6), as a step map.

Design: ``scipy.signal.butter(order, fc, fs=fs, output="sos")`` — the analogue
Butterworth ``|H(jΩ)|² = 1/(1 + (Ω/Ωc)^{2n})`` mapped by the bilinear transform with the
cutoff pre-warped, so the digital magnitude at fc is exactly ``1/√2`` (−3.0103 dB).
Thesis: order 5, Fc 50 Hz, Fs 1 kHz.

Realisation: cascaded second-order sections in transposed direct form II (the form of
``scipy.signal.sosfilt``), section j with coefficients ``b0 b1 b2 1 a1 a2``::

    y_j   = b0·x_j + z1_j
    z1_j ← b1·x_j − a1·y_j + z2_j
    z2_j ← b2·x_j − a2·y_j,        x_{j+1} = y_j

State layout ``x_c = [z1_0, z2_0, z1_1, z2_1, …]`` (2 per section, signal units).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.signal as sig
from numpy.typing import NDArray

from wristdyn.control.base import StepMap
from wristdyn.exceptions import ParameterError
from wristdyn.params import require_positive, sourced
from wristdyn.symbolic import entries, vertcat


@dataclass(frozen=True)
class ButterworthLowpass(StepMap):
    """Discrete Butterworth low-pass filter.

    order: filter order n [1], integer ≥ 1
    fc: cutoff (−3 dB) frequency [Hz], 0 < fc < fs/2
    fs: sampling frequency [Hz], > 0
    """

    order: int = sourced(5, "1", "thesis 3.6 (order 5)")
    fc: float = sourced(50.0, "Hz", "thesis 3.6 (cutoff 50 Hz)")
    fs: float = sourced(1000.0, "Hz", "thesis 3.6 (sampling 1000 Hz)")
    sos: NDArray[np.float64] = field(
        init=False,
        repr=False,
        compare=False,
        metadata={"unit": "1", "source": "scipy.signal.butter(order, fc, fs=fs, output='sos')"},
    )

    def __post_init__(self) -> None:
        if isinstance(self.order, bool) or int(self.order) != self.order or self.order < 1:
            raise ParameterError(
                f"ButterworthLowpass: order must be an integer >= 1, got {self.order!r}"
            )
        require_positive("ButterworthLowpass", fc=self.fc, fs=self.fs)
        if self.fc >= self.fs / 2:
            raise ParameterError(
                f"ButterworthLowpass: fc must be below the Nyquist frequency fs/2 = "
                f"{self.fs / 2!r} Hz, got fc={self.fc!r}"
            )
        sos = sig.butter(int(self.order), self.fc, btype="low", fs=self.fs, output="sos")
        sos = np.asarray(sos, dtype=float)
        sos.setflags(write=False)
        object.__setattr__(self, "sos", sos)

    @property
    def ts(self) -> float:
        """Sample time ``1/fs`` [s]."""
        return 1.0 / self.fs

    @property
    def state_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """``z1_j``, ``z2_j`` for every section j."""
        return tuple(f"z{i}_{j}" for j in range(self.sos.shape[0]) for i in (1, 2))

    def defaults(self) -> dict[str, Any]:
        """No overridable parameters (the coefficients follow from order, fc, fs)."""
        return {}

    def init_state(self, x0: float = 0.0) -> NDArray[np.float64]:
        """Steady state for a constant input x0 (output = x0) [signal unit].

        x0: constant input the filter has been seeing [signal unit]
        """
        zi = np.asarray(sig.sosfilt_zi(self.sos), dtype=float)
        return (zi * x0).reshape(-1)

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample: ``inputs = (x,)`` [signal unit]; returns ``(x_c_next, y)``."""
        (x,) = inputs
        z = entries(x_c, 2 * self.sos.shape[0])
        nxt = []
        for j, (b0, b1, b2, _a0, a1, a2) in enumerate(self.sos.tolist()):
            z1, z2 = z[2 * j], z[2 * j + 1]
            y = b0 * x + z1
            nxt.append(b1 * x - a1 * y + z2)
            nxt.append(b2 * x - a2 * y)
            x = y
        return vertcat(*nxt), x

    def frequency_response(self, f: Any) -> NDArray[np.complex128]:
        """Complex gain ``H(e^{j2πf/fs})`` at frequencies f [Hz] (from the SOS) [1]."""
        _, h = sig.sosfreqz(self.sos, worN=np.atleast_1d(np.asarray(f, dtype=float)), fs=self.fs)
        return np.asarray(h)

    def transfer_function(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(b, a)`` polynomial coefficients in z⁻¹ (for loop analysis) [1]."""
        b, a = sig.sos2tf(self.sos)
        return np.asarray(b, dtype=float), np.asarray(a, dtype=float)
