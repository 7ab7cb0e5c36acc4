# The public API as editors and type checkers see it; at run time __init__.py loads each name on
# first use (see _API there, which tests/code/test_layout.py keeps equal to this list).
from granular_impact.analysis.collapse import fit_law as fit_law
from granular_impact.analysis.collapse import scaled_spread as scaled_spread
from granular_impact.analysis.collapse import shape_collapse as shape_collapse
from granular_impact.analysis.collapse import t_stop_law as t_stop_law
from granular_impact.analysis.collapse import z_stop_law as z_stop_law
from granular_impact.analysis.config import CollapseConfig as CollapseConfig
from granular_impact.analysis.config import DragConfig as DragConfig
from granular_impact.analysis.config import SmoothingConfig as SmoothingConfig
from granular_impact.analysis.config import TrackerConfig as TrackerConfig
from granular_impact.analysis.drag import group_drag as group_drag
from granular_impact.analysis.kinematics import kinematics as kinematics
from granular_impact.analysis.tracking import Roi as Roi
from granular_impact.analysis.tracking import track_video as track_video
from granular_impact.io.photron import Video as Video
from granular_impact.io.photron import read_header as read_header
from granular_impact.io.runs import read_runs as read_runs
from granular_impact.stages.collapse import collapse_campaign as collapse_campaign
from granular_impact.stages.drag import drag_campaign as drag_campaign
from granular_impact.stages.kinematics import kinematics_campaign as kinematics_campaign
from granular_impact.stages.track import track_campaign as track_campaign

__version__: str
__all__: list[str]
