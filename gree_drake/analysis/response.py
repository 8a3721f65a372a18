"""A frequency response (:class:`FrequencyResponse`): its data, a short repr, a
table in Jupyter and its Bode plot over Hz."""
from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np

from ..figures import axes_given, panels


@dataclass(repr=False)
class FrequencyResponse:
    """A frequency response: ``f_hz`` (Hz) and the complex ``response``.

    Attributes
    ----------
    f_hz : ndarray
        Frequencies, Hz.
    response : ndarray
        The complex response at each (output units per input unit).
    label : str
        What it is the response of (``"elevation -> elevation_error"``).
    """

    f_hz: np.ndarray
    response: np.ndarray
    label: str = ""

    @property
    def magnitude_db(self) -> np.ndarray:
        """``20 log10 |response|``, dB."""
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase, degrees."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    def peak(self) -> tuple:
        """``(f_hz, magnitude_db)`` where the magnitude is largest."""
        k = int(np.argmax(np.abs(self.response)))
        return float(self.f_hz[k]), float(self.magnitude_db[k])

    def plot(self, axes=None, label: str | None = None, *, ax=None, **line_kw):
        """Bode plot over Hz: magnitude (dB) above, phase (deg) below.

        Parameters
        ----------
        axes : sequence of two Axes, optional
            Magnitude and phase panels to draw on (to overlay responses);
            by default a new figure.
        ax : sequence of two Axes, optional
            The same, by python-control's name.
        label : str, optional
            The legend entry (default ``self.label``).
        **line_kw
            Passed to ``Axes.semilogx``.

        Returns
        -------
        matplotlib.figure.Figure
        """
        fig, (mag, phase) = panels(2, axes_given(axes, ax), figsize=(8, 6), sharex=True)
        text = self.label if label is None else label
        mag.semilogx(self.f_hz, self.magnitude_db, label=text or None, **line_kw)
        phase.semilogx(self.f_hz, self.phase_deg, **line_kw)
        mag.set_ylabel("magnitude, dB")
        phase.set_ylabel("phase, deg")
        phase.set_xlabel("frequency, Hz")
        for ax in (mag, phase):
            ax.grid(True, which="both", alpha=0.3)
        if text:
            mag.legend(fontsize=8)
        return fig

    def __repr__(self) -> str:
        if not len(self.f_hz):
            return f"<FrequencyResponse {self.label}: no points>"
        f, db = self.peak()
        return (f"<FrequencyResponse {self.label + ': ' if self.label else ''}"
                f"{len(self.f_hz)} points, {self.f_hz[0]:.4g}-{self.f_hz[-1]:.4g} Hz; "
                f"peak {db:.4g} dB at {f:.4g} Hz>")

    def _repr_html_(self) -> str:
        if not len(self.f_hz):
            return html.escape(repr(self))
        f, db = self.peak()
        rows = [("points", str(len(self.f_hz))),
                ("range", f"{self.f_hz[0]:.4g} - {self.f_hz[-1]:.4g} Hz"),
                ("peak", f"{db:.4g} dB at {f:.4g} Hz"),
                ("first", f"{self.magnitude_db[0]:.4g} dB, {self.phase_deg[0]:.4g} deg"),
                ("last", f"{self.magnitude_db[-1]:.4g} dB, {self.phase_deg[-1]:.4g} deg")]
        body = "".join(f"<tr><td>{k}</td><td>{v}</td></tr>" for k, v in rows)
        return (f"<b>FrequencyResponse</b> {html.escape(self.label)}<table>{body}</table>")
