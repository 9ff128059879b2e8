"""The node's optional rerun sink over its life (no ROS; rerun is imported only when a sink is asked
for): the stream of the `rerun` parameter, a new numbered recording per model rebuild (PATH, then
name.1.rrd, ...), and the footers of ended recordings written before the process ends."""
from __future__ import annotations

from collections.abc import Callable

__all__ = ["RerunRecording"]


class RerunRecording:
    """`stream`: the open rerun stream (None when the `rerun` parameter is off). `log(text)` reports
    the viewer URL, the file recorded to and each file's closing report."""

    def __init__(self, values: dict, sim, log: Callable[[str], None]):
        self._log = log
        self._segment = 0                 # saved recording n of this run: PATH, then name.n.rrd
        self._closed: list = []           # ended recordings whose footer may still be written
        self.stream = self._open(values, sim)

    def log_tick(self, state, gust_mps: float, gust_input) -> None:
        """One tick's SimState with the applied gust velocity (m/s), its turbulence part (a GustInput's,
        when it has turbulence) and the Kuessner gust states."""
        turbulence = gust_input.turbulence_mps if gust_input.turbulence is not None else None
        self.stream.log_sim_state(state, gust_mps, turbulence, self._kussner)

    def _open(self, values: dict, sim):
        """The rerun stream of the `rerun` parameter (None when off)."""
        self._kussner = sim.model.gust_states    # indices of the Kuessner states in x_a
        if values["rerun"] == "off":
            return None
        from wing_sim.viz import rerun_stream

        sink = rerun_stream.parse_sink(values["rerun"]).numbered(self._segment)
        stream = rerun_stream.open_sink(sink, wing=sim.model.model, n_bending=values["bending_modes"],
                                        n_torsion=values["torsion_modes"], exaggeration=values["rerun_exaggeration"])
        if stream is not None and stream.viewer_url:
            self._log(f"rerun viewer: {stream.viewer_url}")
        if stream is not None and sink.kind == "save":
            self._log(f"rerun: recording to {sink.path}")
        return stream

    def restart(self, values: dict, sim) -> None:
        """A rebuilt model (new modes, time from 0): end the recording in the background, open the next."""
        if self.stream is not None:
            self.close(wait=False)
            self._segment += 1
            self.stream = self._open(values, sim)

    def close(self, wait: bool) -> None:
        """End the recording; a saved file gets its footer (rerun_stream.finish_rrd), in the
        background when wait is False (a model rebuild: the loop must not stall)."""
        stream, self.stream = self.stream, None
        stream.close(wait=wait)
        self._closed.append(stream)

    def finish(self) -> None:
        """End the open recording and wait until every ended one has its footer."""
        if self.stream is not None:
            self.close(wait=True)
        for stream in self._closed:
            report = stream.wait_finished()
            if report is not None:
                self._log(f"rerun: {stream.sink.path} closed: {report}")
