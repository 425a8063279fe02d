"""The held vessel's silhouette in the wrist camera and the tags it hides: pinhole geometry, no simulator.

The camera frame is OpenCV's (x right, y down, z along the optical axis); the vessel hangs below
the axis in front of the lens, its axis pointing image-up (−y), as it does in the fingers of a
level tool.
"""

import numpy as np
import pytest

from executive.perception.fiducials import Detection
from executive.perception.occlusion import cuts, silhouette, tags_hidden, unhidden

K = np.array([[483.0, 0.0, 424.0], [0.0, 483.0, 240.0], [0.0, 0.0, 1.0]])
R, H, FILL = 0.033, 0.09, 0.058  #: the 250 mL beaker's radius, height and a 200 mL fill (m)


def _vessel(depth: float = 0.25, below: float = 0.15) -> np.ndarray:
    """The vessel's bottom centre ``below`` m under the axis at ``depth`` m, its z (axis) pointing image-up."""
    X = np.eye(4)
    X[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # z_B = −y_C
    X[:3, 3] = (0.0, below, depth)
    return X


def _quad(u: float, v: float, half: float) -> np.ndarray:
    return np.array([[u - half, v - half], [u + half, v - half], [u + half, v + half], [u - half, v + half]])


def _sil(**kw):
    return silhouette(K, np.eye(4), _vessel(**kw), R, H, FILL)


def test_the_far_rim_is_the_outline_top_and_the_liquid_lies_below_it():
    """Seen from above the rim, the rim's far point is the highest point of the vessel's image: perspective puts
    the farther of two points at the same height nearer the horizon (v = cy + f·y/z); the liquid's surface, lower,
    is seen lower."""
    s = _sil()
    top_y = 0.15 - H  # the rim, m below the axis
    far = 240.0 + 483.0 * top_y / (0.25 + R)
    near = 240.0 + 483.0 * top_y / (0.25 - R)
    assert float(s.lines[:, 1].min()) == pytest.approx(far, abs=0.05)
    assert near > far + 10  # the near rim is lower in the image: the opening is seen as an ellipse
    surface = 240.0 + 483.0 * (0.15 - FILL) / (0.25 + R)  # the liquid surface's far point
    assert float(s.liquid[:, 1].min()) == pytest.approx(surface, abs=0.05)
    gaps = np.linalg.norm(np.diff(s.lines, axis=0), axis=1)
    assert np.median(gaps) <= 1.0  # the lines are sampled densely enough that no tag slips between two points


def test_a_tag_is_cut_by_the_rim_or_the_liquid_and_seen_through_the_far_wall_above_the_liquid():
    """A tag 5 px above the far rim is clear with a 3 px margin and cut with 8 px; one across the rim is cut; one
    inside the mouth's ellipse, clear of the rim, is seen through the mouth and the far wall above the liquid;
    one on the liquid is cut."""
    s = _sil()
    top = float(s.lines[:, 1].min())
    above = _quad(424.0, top - 5.0 - 20.0, 20.0)  # its bottom edge 5 px above the rim
    assert not cuts(s, above, 3.0)
    assert cuts(s, above, 8.0)
    across = _quad(424.0, top, 20.0)
    assert cuts(s, across, 3.0)
    near = 240.0 + 483.0 * (0.15 - H) / (0.25 - R)  # the near rim's lowest point, below the middle of the mouth
    through = _quad(424.0, (top + near) / 2, 5.0)  # seen through the mouth and the far wall, above the liquid
    assert (near - top) / 2 > 5.0 + 3.0 and not cuts(s, through, 3.0)
    surface = float(s.liquid[:, 1].min())
    on_liquid = _quad(424.0, surface + 15.0, 5.0)
    assert cuts(s, on_liquid, 3.0)
    beside = _quad(424.0 + 300.0, top + 30.0, 20.0)  # level with the vessel, far to its side
    assert not cuts(s, beside, 3.0)
    kept = unhidden((Detection(1, above), Detection(2, across), Detection(3, beside)), s, 3.0)
    assert [d.id for d in kept] == [1, 3]
    assert not cuts(None, above, 3.0)  # an empty hand hides nothing


def test_a_tag_cut_by_the_vessel_out_of_the_image_or_behind_the_lens_is_hidden():
    """The prediction from believed corners: a tag seen over the rim is visible; one behind the liquid, one beyond
    the image's edge and one behind the camera are not."""
    s = _sil()

    def tag(x: float, y: float, z: float, size: float = 0.04) -> np.ndarray:  # facing the camera
        h = size / 2
        return np.array([[x - h, y - h, z], [x + h, y - h, z], [x + h, y + h, z], [x - h, y + h, z]])

    over_rim = tag(0.0, 0.0, 0.40)  # at the axis: far above the rim's image
    behind_liquid = tag(0.0, 0.16, 0.40)
    off_image = tag(0.40, 0.0, 0.40)  # 45° aside: beyond the 41° half-width of an 848 px image at f = 483 px
    behind_lens = tag(0.0, 0.0, -0.30)
    assert tags_hidden(K, np.eye(4), s, [over_rim], 10.0, size=(848, 480)) == 0
    assert tags_hidden(K, np.eye(4), s, [behind_liquid], 10.0, size=(848, 480)) == 1
    assert tags_hidden(K, np.eye(4), s, [off_image, behind_lens, over_rim], 10.0, size=(848, 480)) == 2


def test_a_vessel_behind_the_camera_has_no_silhouette():
    """No point of it is in front of the lens, so it hides nothing."""
    assert _sil(depth=-0.5) is None
