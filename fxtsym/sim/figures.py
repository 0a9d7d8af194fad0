"""Figures matching the paper's Figures 2-4, plus thrust and torques (PNG, matplotlib Agg).

Each PNG is written through :class:`fxtsym.core.files.OutputFolder` (temporary name, then rename)."""
from __future__ import annotations

from matplotlib.figure import Figure

from .engine import SimResult

__all__ = ["write_figures", "new_figure"]

_AX = ("x", "y", "z")


def new_figure(nrows, ncols, figsize, sharex=False):
    """A figure and its axes, made without pyplot.

    Parameters
    ----------
    nrows, ncols : int
        The grid of axes.
    figsize : tuple of float
        Width and height in inches.
    sharex : bool
        Whether the axes share the x axis.

    Returns
    -------
    (matplotlib.figure.Figure, axes)
        No global backend is chosen (a notebook that imports fxtsym keeps its own); ``savefig`` draws a PNG
        with the Agg canvas it picks for the format.
    """
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, sharex=sharex)


def _save(fig, folder, name):
    fig.tight_layout()
    with folder.open(name) as fh:
        fig.savefig(fh, format="png", dpi=110, metadata={"Software": None})


def write_figures(r: SimResult, out) -> list:
    """The four figures of ``r`` into ``out`` (an :class:`~fxtsym.core.files.OutputFolder`); their names."""
    t = r.t
    files = []
    fig, ax = new_figure(2, 1, figsize=(7, 6), sharex=True)
    for i in range(3):
        ax[0].plot(t, r.cmd("e_p")[:, i], label=f"$e_{{p,{_AX[i]}}}$")
        ax[1].plot(t, r.cmd("e_v")[:, i], label=f"$e_{{v,{_AX[i]}}}$")
        ax[1].plot(t, -r.d1[:, i], "--", lw=0.8, color=f"C{i}", label=f"$-d_{{1,{_AX[i]}}}$")
    ax[0].set_ylabel("a) position error $e_p$ (m)")
    ax[1].set_ylabel("b) velocity error $e_v$ (m/s)")
    ax[1].set_xlabel("t (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(ncol=3, fontsize=8)
    fig.suptitle("Fig. 2: position and velocity tracking errors")
    _save(fig, out, "fig2_position_velocity_errors.png")
    files.append("fig2_position_velocity_errors.png")

    q = r.cmd("q_e")
    fig, ax = new_figure(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t, q[:, 0])
    ax[0].set_ylabel(r"a) scalar part $\eta$")
    for i in range(3):
        ax[1].plot(t, q[:, 1 + i], label=rf"$\epsilon_{_AX[i]}$")
    ax[1].set_ylabel(r"b) vector part $\epsilon$")
    ax[1].set_xlabel("t (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[1].legend(ncol=3, fontsize=8)
    fig.suptitle("Fig. 3: attitude error quaternion")
    _save(fig, out, "fig3_attitude_error.png")
    files.append("fig3_attitude_error.png")

    fig, ax = new_figure(1, 1, figsize=(7, 3.5))
    for i in range(3):
        ax.plot(t, r.cmd("e_omega")[:, i], lw=0.7, label=rf"$e_{{\omega,{_AX[i]}}}$")
    ax.set_ylabel(r"$e_\omega$ (rad/s)")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=3, fontsize=8)
    fig.suptitle("Fig. 4: angular velocity error")
    _save(fig, out, "fig4_angular_velocity_error.png")
    files.append("fig4_angular_velocity_error.png")

    fig, ax = new_figure(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t, r.cmd("thrust"), lw=0.7)
    ax[0].set_ylabel("thrust f (N)")
    for i in range(3):
        ax[1].plot(t, r.cmd("torque")[:, i], lw=0.5, label=rf"$\tau_{_AX[i]}$")
    ax[1].set_ylabel(r"torque $\tau$ (N m)")
    ax[1].set_xlabel("t (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[1].legend(ncol=3, fontsize=8)
    fig.suptitle("Commands")
    _save(fig, out, "commands_thrust_torque.png")
    files.append("commands_thrust_torque.png")

    if r.rotor is not None:
        fig, ax = new_figure(2, 1, figsize=(7, 6), sharex=True)
        f = r.rotor_cmd("rotor_thrust")
        for i in range(4):
            ax[0].plot(t, f[:, i], lw=0.6, label=f"rotor {i + 1} (command)")
            if r.rotor_state is not None:
                ax[0].plot(t, r.rotor_state[:, i], "--", lw=0.6, color=f"C{i}")
        ax[0].set_ylabel("rotor thrust (N); dashed: actual (lagged)")
        ax[1].plot(t, r.rotor_cmd("saturated"), lw=0.6, label="mixer changed the command")
        ax[1].plot(t, r.rotor_cmd("yaw_scale"), lw=0.6, label="yaw scale")
        ax[1].plot(t, r.rotor_cmd("roll_pitch_scale"), lw=0.6, label="roll/pitch scale")
        ax[1].set_xlabel("t (s)")
        for a in ax:
            a.grid(True, alpha=0.3)
            a.legend(ncol=2, fontsize=8)
        fig.suptitle("Rotors: mixer output")
        _save(fig, out, "rotors.png")
        files.append("rotors.png")
    return files
