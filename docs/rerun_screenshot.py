"""Picture of a squama recording in the rerun viewer (the README's figure).

    cargo run --release --features rerun -- run scenes/config-3.toml --rerun out/config-3.rrd
    python3 docs/rerun_screenshot.py out/config-3.rrd docs/rerun-config-3.png

The viewer's start-up notices may cover the top right corner if it saves the picture
before they fade: run it again.

Needs the rerun viewer of the SDK's version (pip install rerun-sdk==0.36.3) and a display
(under Xvfb it renders with Mesa's llvmpipe through Vulkan). The layout is a blueprint: the
scene, the two force series and the rotations, the time cursor following the last frame.
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import rerun.blueprint as rrb


# The whole run on the depth axis (micrometres).
WHOLE_RUN = rrb.TimeAxis(
    view_range=rrb.TimeRange(
        start=rrb.TimeRangeBoundary.absolute(seq=0),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
    )
)


def main(rrd: str, png: str) -> None:
    blueprint = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(
                origin="/scene",
                name="scene (mm; colour: load on the scale)",
                visual_bounds=rrb.VisualBounds2D(x_range=[30.0, 180.0], y_range=[-35.0, 25.0]),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    origin="/plots/force", name="indenter force (N)", axis_x=WHOLE_RUN
                ),
                rrb.TimeSeriesView(
                    origin="/plots/rotation", name="scale rotation (deg)", axis_x=WHOLE_RUN
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="depth_um", play_state="following", state="collapsed"),
    )
    with tempfile.TemporaryDirectory() as tmp:
        rbl = Path(tmp) / "squama.rbl"
        blueprint.save("squama", rbl)
        env = dict(os.environ, WINIT_X11_SCALE_FACTOR="1")  # one pixel per point
        subprocess.run(
            ["rerun", "--screenshot-to", png, "--window-size", "1400x900", rrd, str(rbl)],
            check=False,  # the viewer may exit non-zero after saving the picture
            env=env,
        )
    if not Path(png).exists():
        sys.exit(f"no picture written to {png}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
