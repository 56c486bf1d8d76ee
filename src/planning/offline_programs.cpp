#include "offline_programs.hpp"

#include <regex>

#include "offline_language.hpp"

namespace vireskill::planning::detail {
namespace {

std::string q(const std::string& s) { return "'" + s + "'"; }  // names never contain quotes (checked by callers)

/// Every line of `code` indented by four spaces (a block under an if).
std::string indent(const std::string& code) {
  std::string out;
  std::size_t from = 0;
  while (from < code.size()) {
    const std::size_t end = code.find('\n', from);
    out += "    " + code.substr(from, end == std::string::npos ? std::string::npos : end - from + 1);
    if (end == std::string::npos) break;
    from = end + 1;
  }
  return out;
}

std::string var(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  if (!name.empty() && std::isdigit(static_cast<unsigned char>(name.front()))) name = "o_" + name;
  return name;
}

Error unsupported(LmpKind kind, std::string_view query) {
  return make_error(ErrorCode::unsupported_instruction, "the offline planner has no " + std::string(to_string(kind)) +
                                                            " program for '" + std::string(query) + "'");
}

const char* kGripperMovable = "movable = parse_query_obj('gripper')\n";

/// Code turning heading `yaw` (a variable name) by a half turn when that
/// brings it within a quarter turn of the hand's own (`hand`): the jaws are
/// the same either way, and the wrist turns the least.
std::string nearest_hand_heading(const std::string& yaw) {
  return "for k in range(3):\n"
         "    if " + yaw + " - hand.yaw > np.pi / 2:\n        " + yaw + " = " + yaw + " - np.pi\n"
         "    if hand.yaw - " + yaw + " > np.pi / 2:\n        " + yaw + " = " + yaw + " + np.pi\n";
}

/// The jaws' opening (cm) for a wall grasp: wide enough for a wall and the
/// error of perceiving it, no wider (the outer finger needs room beside it).
const std::string kWallJawsCm = "max(5, 0.7 * hand.max_opening_cm)";

std::string speed_lines(const std::string& speed) {
  if (speed.empty() || speed == "100") return "";
  return "velocity_map = get_velocity_map('" + speed + "% speed everywhere')\n";
}
std::string execute_line(bool affordance, bool velocity, bool gripper) {
  std::string s = "execute(movable";
  if (affordance) s += ", affordance_map=affordance_map";
  if (velocity) s += ", velocity_map=velocity_map";
  if (gripper) s += ", gripper_map=gripper_map";
  return s + ")\n";
}
std::string move_to(const std::string& affordance_query, const std::string& speed, const std::string& rotation_query = "") {
  const std::string v = speed_lines(speed);
  std::string s = std::string(kGripperMovable) + "affordance_map = get_affordance_map(" + q(affordance_query) + ")\n";
  if (!rotation_query.empty()) s += "rotation_map = get_rotation_map(" + q(rotation_query) + ")\n";
  s += v + "execute(movable, affordance_map=affordance_map";
  if (!rotation_query.empty()) s += ", rotation_map=rotation_map";
  if (!v.empty()) s += ", velocity_map=velocity_map";
  return s + ")\n";
}

/// True for a phrase naming a whole object (not a part of one, the table or the gripper).
/// A knob is a part that turns, not an object to pick: approaching it keeps
/// the hand as it is (the turn's own program takes it by its top).
bool whole_object(const std::string& phrase) {
  return phrase != "gripper" && phrase != "table" && phrase.find("handle of the ") == std::string::npos &&
         phrase.find(" end of the ") == std::string::npos && phrase.find(" rim of the ") == std::string::npos &&
         kind_of(phrase) != "knob";  // " end of the " covers "raised end of the "
}

// Whether `v` is taken by its wall: the jaws do not fit across its narrow
// side with 1.5 cm to spare (perception's error and the approach's), and it
// has an opening for a finger to go into (a bowl, a mug) or is wider than
// the jaws by more than 0.5 cm. A closed object up to that wide (a moka pot,
// whose box holds its spout and flared base) is taken across its narrow side
// with the jaws wide open: it has no inside for a wall grasp's finger.
std::string too_wide(const std::string& v) {
  return "(" + v + ".narrow_cm > hand.max_opening_cm - 1.5 and (" + v + ".open_top or " + v +
         ".narrow_cm > hand.max_opening_cm + 0.5))";
}

/// Code choosing the wall of `v` (an object too wide for the jaws) to take:
/// of its four walls, the one with the most room outside it (up to 15 cm)
/// to whatever else stands beside it, nearer the hand on a tie; the back and
/// front walls (jaws along x) only with 5 cm more room than the left and
/// right (jaws along y, as a rim grasp the plan names: on the floating
/// gripper's first attempts the jaws along x met bowls' walls more often);
/// walls whose jaw heading the hand already has get 6 cm more, and the wall
/// the hand is over (within 3 cm) 10 cm more, so the grasp keeps the wall the
/// approach chose and turned the wrist to (the hand above the object hides
/// part of it, and the rooms seen then differ: a bowl's approach over one
/// wall was followed by a grasp of the other, 7 cm away, on a slant).
/// Binds `side` (0 left, 1 right, 2 back, 3 front), and `px`, `py`: the voxel
/// half a centimetre inside that wall, in line with the middle. Needs `hand`.
std::string wall_choice(const std::string& v) {
  return "(wx0, wy0, wz0), (wx1, wy1, wz1) = " + v + ".aabb\n"
         "(ox0, oy0, oz0), (ox1, oy1, oz1) = " + v + ".aabb\n"
         // An open container's walls are its rim's: the top's box when it
         // spans most of the object (a mug's rim, not its handle's end; a
         // moka pot's lid knob is no rim).
         "(tx0, ty0, tz0), (tx1, ty1, tz1) = " + v + ".top_aabb\n"
         "if tx1 - tx0 >= 0.6 * (wx1 - wx0) and ty1 - ty0 >= 0.6 * (wy1 - wy0):\n"
         "    wx0, wy0, wx1, wy1 = tx0, ty0, tx1, ty1\n"
         "wcx, wcy = (wx0 + wx1) / 2, (wy0 + wy1) / 2\n"
         "rx, ry = index2cm(1, 'x'), index2cm(1, 'y')\n"
         "rooms = [15, 15, 15, 15]\n"
         // What holds the object (the drawer or cabinet it stands in: its box
         // holds the object's middle) is no neighbour beside a wall.
         "others = []\n"
         "holders = []\n"
         "for name in objects:\n"
         "    if name != " + v + ".name:\n"
         "        n = detect(name, missing_ok=True)\n"
         "        if n is not None:\n"
         "            (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "            if not (a0 <= wcx and wcx <= a1 and b0 <= wcy and wcy <= b1):\n"
         "                others.append(n)\n"
         "            else:\n"
         "                holders.append(n)\n"
         "for n in others:\n"
         "    (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "    if c1 > wz0 + 1 / index2cm(1, 'z'):\n"
         "        if a1 >= wcx - 4 / rx and a0 <= wcx + 4 / rx:\n"
         "            if (b0 + b1) / 2 < wcy:\n"
         "                rooms[0] = min(rooms[0], max(0, (wy0 - b1) * ry))\n"
         "            else:\n"
         "                rooms[1] = min(rooms[1], max(0, (b0 - wy1) * ry))\n"
         "        if b1 >= wcy - 4 / ry and b0 <= wcy + 4 / ry:\n"
         "            if (a0 + a1) / 2 < wcx:\n"
         "                rooms[2] = min(rooms[2], max(0, (wx0 - a1) * rx))\n"
         "            else:\n"
         "                rooms[3] = min(rooms[3], max(0, (a0 - wx1) * rx))\n"
         // What holds the object (a drawer's front panel 2 cm from a bowl's
         // wall, the cabinet's top over the back of its open drawer) counts
         // by its points: beside each wall, the voxel columns outwards up to
         // 6 cm, a finger wide (3 cm); the first with points higher than 1 cm
         // over the object's bottom ends the room a voxel short of it (two
         // points a voxel apart may lie almost two voxels apart).
         "rz = index2cm(1, 'z')\n"
         "for n in holders:\n"
         "    for k in range(4):\n"
         "        r = rx if k >= 2 else ry\n"
         "        for j in range(1, int(6 / r) + 2):\n"
         "            if (j - 1) * r < rooms[k]:\n"
         "                if k == 0:\n"
         "                    t = top_within(n, wcx - 1.5 / rx, wy0 - j - 0.5, wcx + 1.5 / rx, wy0 - j + 0.5)\n"
         "                elif k == 1:\n"
         "                    t = top_within(n, wcx - 1.5 / rx, wy1 + j - 0.5, wcx + 1.5 / rx, wy1 + j + 0.5)\n"
         "                elif k == 2:\n"
         "                    t = top_within(n, wx0 - j - 0.5, wcy - 1.5 / ry, wx0 - j + 0.5, wcy + 1.5 / ry)\n"
         "                else:\n"
         "                    t = top_within(n, wx1 + j - 0.5, wcy - 1.5 / ry, wx1 + j + 0.5, wcy + 1.5 / ry)\n"
         "                if t is not None and t > wz0 + 1 / rz:\n"
         "                    rooms[k] = (j - 1) * r\n"
         "points = [[wcx, wy0 + 0.5 / ry], [wcx, wy1 - 0.5 / ry], [wx0 + 0.5 / rx, wcy], [wx1 - 0.5 / rx, wcy]]\n"
         // The palm, long across the jaws, reaches out past the wall: a wall
         // whose palm box (at its lowest, 1 cm above the object's top) meets
         // a taller neighbour is blocked, however much room beside it.
         "under = wz1 + 1 / index2cm(1, 'z')\n"
         "pl, pw = hand.palm_length_cm / 2 + 0.5, hand.palm_width_cm / 2 + 0.5\n"
         "blocked = [0, 0, 0, 0]\n"
         "for n in others:\n"
         "    if n.aabb[1][2] + 1 > under:\n"
         "        (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "        for k in range(4):\n"
         "            ex, ey = pw, pl\n"
         "            if k >= 2:\n"
         "                ex, ey = pl, pw\n"
         "            dx, dy = ((a0 + a1) / 2 - points[k][0]) * rx, ((b0 + b1) / 2 - points[k][1]) * ry\n"
         "            if abs(dx) < ex + (a1 - a0 + 1) * rx / 2 and abs(dy) < ey + (b1 - b0 + 1) * ry / 2:\n"
         "                blocked[k] = 1\n"
         // A wall the object's own box reaches past by over 1.5 cm (a mug's
         // handle beyond its rim) is blocked: the outer finger lands on it.
         "own = [(wy0 - oy0) * ry, (oy1 - wy1) * ry, (wx0 - ox0) * rx, (ox1 - wx1) * rx]\n"
         "for k in range(4):\n"
         "    if own[k] > 1.5:\n"
         "        blocked[k] = 1\n"
         // The open jaws' outer finger reaches half their opening beyond the
         // wall, less the half centimetre the TCP is inside it, and is itself
         // a centimetre thick: with less room than half the opening (rooms
         // are measured to within a voxel) it lands on what stands there.
         "for k in range(4):\n"
         "    if rooms[k] < " + kWallJawsCm + " / 2:\n"
         "        blocked[k] = 1\n"
         // The hand itself, with the arm behind it, where it comes to go
         // down onto each wall (the fingertips 9 cm over the top): out of the
         // arm's reach, or the wrist against what stands beside, which the
         // boxes above do not see. (Lower down, the hand straddling a wall
         // inside a drawer meets the carcass in the probe's world although
         // the grasp's own motion, allowed its contacts, gets there.)
         "hz0 = wz1 + (hand.tip_depth_cm + 9) / rz\n"
         "jaws = min(1, " + kWallJawsCm + " / hand.max_opening_cm)\n"
         "for j in range(4):\n"
         "    if blocked[j] == 0:\n"
         "        wyaw = 0 if j < 2 else np.pi / 2\n" +
         indent(indent(nearest_hand_heading("wyaw"))) +
         "        if not hand_fits(points[j][0], points[j][1], hz0, wyaw, jaws):\n"
         "            blocked[j] = 1\n"
         "hx, hy, hz = hand.position\n"
         "side = 0\n"
         "best = -1000\n"
         "for k in range(4):\n"
         "    far = (((points[k][0] - hx) * rx) ** 2 + ((points[k][1] - hy) * ry) ** 2) ** 0.5\n"
         "    score = rooms[k] - 0.05 * far - 30 * blocked[k]\n"
         "    if far < 3:\n"
         "        score = score + 10\n"
         "    if k >= 2:\n"
         "        score = score - 5\n"
         "    wyaw = 0 if k < 2 else np.pi / 2\n"
         "    if abs(((hand.yaw - wyaw + np.pi / 2) % np.pi) - np.pi / 2) < 0.3:\n"
         "        score = score + 6\n"
         "    if score > best:\n"
         "        best = score\n"
         "        side = k\n"
         "px, py = points[side][0], points[side][1]\n";
}

/// Code sliding the grasp point (cx, cy) of `v`, an object the jaws fit
/// across with its narrow axis at heading `yaw` (a variable name), along its
/// other axis so that the palm (a long box across the jaws, above the
/// fingers, its underside at voxel height `under`) clears every neighbour
/// that stands higher than that: of slides of 0, 0.5, -0.5, 1, ... cm, up to
/// 1 cm short of the object's end (`half` cm from its middle: the fingers
/// stay on it), the first whose palm (grown by the collision margin, 0.5 cm)
/// overlaps no neighbour's box binds `slide` (None when none does). Packed groceries
/// put a taller can beside a flat box. Needs `hand`.
std::string palm_slide_search(const std::string& v, const std::string& yaw, const std::string& under,
                              const std::string& half) {
  return "rx, ry, rz = index2cm(1, 'x'), index2cm(1, 'y'), index2cm(1, 'z')\n"
         "ax, ay = np.cos(" + yaw + "), np.sin(" + yaw + ")\n"
         "bx, by = 0 - ay, ax\n"
         "pl, pw = hand.palm_length_cm / 2 + 0.5, hand.palm_width_cm / 2 + 0.5\n"
         "ex, ey = abs(ax) * pl + abs(bx) * pw, abs(ay) * pl + abs(by) * pw\n"
         "under = " + under + "\n"
         "room = max(0, " + half + " - 1)\n"
         "others = []\n"
         "for name in objects:\n"
         "    if name != " + v + ".name:\n"
         "        n = detect(name, missing_ok=True)\n"
         "        if n is not None and n.aabb[1][2] + 1 > under:\n"
         "            others.append(n)\n"
         "slide = None\n"
         "for s in [0, 0.5, -0.5, 1, -1, 1.5, -1.5, 2, -2, 2.5, -2.5, 3, -3, 3.5, -3.5, 4, -4, 5, -5, 6, -6]:\n"
         "    if slide is None and abs(s) <= room:\n"
         "        px, py = cx * rx + s * bx, cy * ry + s * by\n"
         "        clear = True\n"
         "        for n in others:\n"
         "            (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "            hx, hy = (a1 - a0 + 1) * rx / 2, (b1 - b0 + 1) * ry / 2\n"
         "            dx, dy = (a0 + a1) * rx / 2 - px, (b0 + b1) * ry / 2 - py\n"
         "            if abs(dx) < ex + hx and abs(dy) < ey + hy:\n"
         "                if abs(dx * ax + dy * ay) < pl + hx * abs(ax) + hy * abs(ay):\n"
         "                    if abs(dx * bx + dy * by) < pw + hx * abs(bx) + hy * abs(by):\n"
         "                        clear = False\n"
         "        if clear:\n"
         "            slide = s\n";
}

/// Code binding `gyaw`, the heading of the axis the jaws close along for
/// `v` (an object they fit across; cx, cy its middle), and `ghalf`, the cm
/// the grasp point may slide across it: of these headings, the first where
/// the palm, at its lowest (1 cm above the object's top), clears the
/// neighbours with a slide (palm_slide_search): the narrow axis; turned
/// 10 or 20 degrees either way while the jaws still fit across the box that
/// way (the palm's end, 10 cm out, swings 2-3 cm off a tall carton beside a
/// flat box); for a round object (its two sides within 15 % + 0.5 cm), the
/// other axis (a can with a tall carton beside it). Else the narrow axis.
/// The grasp's rotation and its point both run this, so they agree. Needs
/// `hand`, `top`.
std::string grasp_heading(const std::string& v) {
  const std::string lowest = "top + 1 / index2cm(1, 'z')";
  return "headings = [[" + v + ".narrow_yaw, " + v + ".long_cm / 2]]\n"
         "for t in [0.1745, -0.1745, 0.349, -0.349]:\n"
         "    if " + v + ".narrow_cm * np.cos(t) + " + v + ".long_cm * abs(np.sin(t)) <= hand.max_opening_cm - 1.5:\n"
         "        headings.append([" + v + ".narrow_yaw + t, " + v + ".long_cm * np.cos(t) / 2])\n"
         "if " + v + ".long_cm < " + v + ".narrow_cm * 1.15 + 0.5:\n"
         "    headings.append([" + v + ".narrow_yaw + np.pi / 2, " + v + ".narrow_cm / 2])\n"
         "found = None\n"
         "for heading in headings:\n"
         "    if found is None:\n" +
         indent(indent("gyaw = heading[0]\n" + palm_slide_search(v, "gyaw", lowest, "heading[1]") +
                       "if slide is not None:\n    found = heading\n")) +
         "if found is None:\n    found = headings[0]\n"
         "gyaw, ghalf = found[0], found[1]\n";
}

/// Code moving the grasp point (cx, cy; the TCP at voxel height z) of `v`
/// along the axis across `gyaw` until the palm clears the neighbours taller
/// than its underside (palm_slide_search); unmoved when no slide clears.
std::string palm_slide(const std::string& v) {
  return grasp_heading(v) +
         palm_slide_search(v, "gyaw", "z + hand.palm_height_cm / rz", "ghalf") +
         "if slide is not None:\n"
         "    cx, cy = int(round(cx + slide * bx / rx)), int(round(cy + slide * by / ry))\n";
}

/// Code binding the way the scene's drawers slide out, from their fronts'
/// outward normals summed (one open drawer shows its inside, not its
/// front; its closed neighbours outvote it): `ax` the axis (0 x, 1 y), `sg`
/// its sign, `res` cm per voxel along it; `drawers` the drawers seen.
const char* kDrawerAxis =
    "drawers = []\n"
    "sx, sy = 0, 0\n"
    "for name in objects:\n"
    "    if name.endswith('drawer'):\n"
    "        k = detect(name, missing_ok=True)\n"
    "        if k is not None:\n"
    "            drawers.append(k)\n"
    "            sx, sy = sx + k.front_normal[0], sy + k.front_normal[1]\n"
    "ax = 0 if abs(sx) >= abs(sy) else 1\n"
    "sg = (1 if sx >= 0 else -1) if ax == 0 else (1 if sy >= 0 else -1)\n"
    "res = index2cm(1, 'x') if ax == 0 else index2cm(1, 'y')\n";
/// For the box (x0, y0, z0), (x1, y1, z1): `fr` its extreme along the way
/// out, `lat` the middle of its other side (needs kDrawerAxis).
const char* kFrontOfBox =
    "fr = ((x1 if sg > 0 else x0) if ax == 0 else (y1 if sg > 0 else y0))\n"
    "lat = (y0 + y1) / 2 if ax == 0 else (x0 + x1) / 2\n";
/// cx, cy from a coordinate `along` the way out and `lat`.
const char* kAlongToXY = "cx, cy = (along, lat) if ax == 0 else (lat, along)\n";
/// `front`: of the scene's drawers, the least far out along the way out (a
/// closed drawer's), as a coordinate along it; `front_depth` how far (cm)
/// its handle stands out of its face (0 without one seen): the carcass's
/// front is its face.
const char* kLeastFront =
    "front = None\nfront_depth = 0\n"
    "for k in drawers:\n"
    "    (kx0, ky0, kz0), (kx1, ky1, kz1) = k.aabb\n"
    "    kf = ((kx1 if sg > 0 else kx0) if ax == 0 else (ky1 if sg > 0 else ky0))\n"
    "    if front is None or sg * kf < sg * front:\n"
    "        front = kf\n"
    "        front_depth = 0\n"
    "        if k.handle_aabb is not None:\n"
    "            front_depth = k.handle_depth_cm\n";

/// cm behind a handle's bar that a closed finger hooks into (one finger,
/// 1-2 cm thick, with a few millimetres each side).
const char* kHookGapCm = "2.5";

/// Code that binds cx, cy (voxel centre of the footprint), top and bottom (voxel z)
/// of an entity phrase: an object or reference, the gripper, the table, a
/// drawer's handle, or an end of an object.
std::string entity(const std::string& phrase) {
  std::smatch m;
  static const std::regex handle("(front of the )?handle of the (.+)");
  static const std::regex end("(left|right|front|back) end of the (.+)");
  static const std::regex rim("(left|right) rim of the (.+)");
  static const std::regex raised("raised end of the (.+)");
  if (std::regex_match(phrase, m, raised)) {
    // A rocker: of the two ends along its length, the one its top leans to
    // (the highest points' box lies off the middle towards the raised end),
    // 1 cm in from it. Pressing it flips the rocker, whichever way it is set.
    const std::string o = m[1], v = var(o);
    return v + " = parse_query_obj(" + q(o) + ")\n(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\n" +
           "(tx0, ty0, tz0), (tx1, ty1, tz1) = " + v + ".top_aabb\n"
           "cx, cy = (x0 + x1) / 2, (y0 + y1) / 2\n"
           "if (x1 - x0) * index2cm(1, 'x') > (y1 - y0) * index2cm(1, 'y'):\n"
           "    cx = x1 - cm2index(1, 'x') if tx0 + tx1 > x0 + x1 else x0 + cm2index(1, 'x')\n"
           "else:\n"
           "    cy = y1 - cm2index(1, 'y') if ty0 + ty1 > y0 + y1 else y0 + cm2index(1, 'y')\n"
           "top = z1\nbottom = z0\n";
  }
  if (std::regex_match(phrase, m, rim)) {
    const std::string o = m[2], v = var(o);
    return v + " = parse_query_obj(" + q(o) + ")\n(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\n" +
           "cx = (x0 + x1) / 2\ncy = " + (m[1] == "left" ? "y0 + 0.5" : "y1 - 0.5") + " / index2cm(1, 'y')\n" +
           "top = z1\nbottom = z0\n";
  }
  if (phrase == "gripper") return "cx, cy, top = parse_query_obj('gripper').position\nbottom = top\n";
  if (phrase == "table") {
    return "table = parse_query_obj('table')\n(x0, y0, z0), (x1, y1, z1) = table.aabb\n"
           "cx, cy = (x0 + x1) / 2, (y0 + y1) / 2\ntop = z1\nbottom = z1\n";
  }
  if (std::regex_match(phrase, m, handle)) {
    const std::string d = m[2], v = var(d);
    // The way out is the drawers' (kDrawerAxis). The handle is what stands
    // out of the front (`handle_aabb`); with room behind its bar for a
    // finger (`handle_gap_cm`) the closed fingers hook in there from above,
    // a third of the way out from the face (the camera sees the bar's front,
    // not its back: the gap is at most what it measures); else the jaws
    // pinch the bar from the front (`pinch`), up to 6 mm behind its front
    // with the fingertips (below the TCP) a centimetre short of the face;
    // `bar` is its height in cm. Unseen, the handle is taken as the front at
    // 60 % of its height.
    std::string s = v + " = parse_query_obj(" + q(d) + ")\n(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\n" +
                    kDrawerAxis + kFrontOfBox + "top = z0 + 0.6 * (z1 - z0)\npinch = True\nhook = 0\ndepth = 0.6\nbar = 2\n" +
                    "if " + v + ".handle_aabb is not None:\n"
                    "    (hx0, hy0, hz0), (hx1, hy1, hz1) = " + v + ".handle_aabb\n"
                    "    fr = ((hx1 if sg > 0 else hx0) if ax == 0 else (hy1 if sg > 0 else hy0))\n"
                    "    lat = (hy0 + hy1) / 2 if ax == 0 else (hx0 + hx1) / 2\n"
                    "    top = (hz0 + hz1) / 2\n"
                    "    pinch = " + v + ".handle_gap_cm < " + kHookGapCm + "\n"
                    "    hook = " + v + ".handle_depth_cm - " + v + ".handle_gap_cm / 3\n"
                    "    depth = max(0, min(0.6, " + v + ".handle_depth_cm - parse_query_obj('gripper').tip_depth_cm - 1))\n"
                    "    bar = (hz1 - hz0 + 1) * index2cm(1, 'z')\n";
    s += m[1].matched ? "along = fr + sg * 1.5 / res\n"
                      : "along = fr - sg * depth / res\nif not pinch:\n    along = fr - sg * hook / res\n";
    return s + kAlongToXY + "bottom = top\n";
  }
  if (std::regex_match(phrase, m, end)) {
    const std::string side = m[1], o = m[2], v = var(o);
    std::string s = v + " = parse_query_obj(" + q(o) + ")\n(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\n"
                    "cx, cy = (x0 + x1) / 2, (y0 + y1) / 2\n";
    if (side == "left") s += "cy = y0 + 1 / index2cm(1, 'y')\n";
    if (side == "right") s += "cy = y1 - 1 / index2cm(1, 'y')\n";
    if (side == "front") s += "cx = x1 - cm2index(2, 'x')\n";
    if (side == "back") s += "cx = x0 + cm2index(2, 'x')\n";
    return s + "top = z1\nbottom = z0\n";
  }
  const std::string v = var(phrase);
  return v + " = parse_query_obj(" + q(phrase) + ")\n(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\n"
             "cx, cy = (x0 + x1) / 2, (y0 + y1) / 2\ntop = z1\nbottom = z0\n";
}

std::string shift(const std::string& cm, const std::string& dir) {
  if (cm.empty() || cm == "0") return "";
  if (dir == "left") return "cy = cy - cm2index(" + cm + ", 'y')\n";
  if (dir == "right") return "cy = cy + cm2index(" + cm + ", 'y')\n";
  if (dir == "front") return "cx = cx + cm2index(" + cm + ", 'x')\n";
  return "cx = cx - cm2index(" + cm + ", 'x')\n";  // back
}

const char* kPointEnd = "affordance_map = get_empty_affordance_map()\naffordance_map[cx, cy, z] = 1\nret_val = affordance_map\n";

/// Code binding the grasp point (cx, cy, z) of `o` at `percent` of its
/// height, and `top` and `tips` (the fingertips' depth below the TCP in
/// voxels): the wall or the slide along the narrow axis the jaws take.
std::string grasp_point(const std::string& o, const std::string& percent) {
  std::string s = entity(o) + "hand = parse_query_obj('gripper')\n";
  // The palm stays above the object's top, and the fingertips (below the
  // TCP) clear of what it stands on, which wins for a flat object.
  s += "z = bottom + (top - bottom) * " + percent + " / 100\n"
       "z = max(z, top - cm2index(hand.palm_height_cm - 1, 'z'))\n"
       "tips = int(np.ceil((hand.tip_depth_cm + 0.8) / index2cm(1, 'z')))\n"
       "z = max(z, bottom + tips)\n";
  if (whole_object(o)) {
    const std::string v = var(o);
    s += "if " + too_wide(v) + ":\n" + indent(wall_choice(v)) + "    cx, cy = px, py\nelse:\n" + indent(palm_slide(v));
    // The fingertips also clear what the object rests on under the grasp
    // point (a bowl on a ramekin or a box): any other object lower than
    // its top whose box holds the point.
    s += "for name in objects:\n"
         "    if name != " + v + ".name:\n"
         "        n = detect(name, missing_ok=True)\n"
         "        if n is not None:\n"
         "            (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "            if a0 - 1 <= cx and cx <= a1 + 1 and b0 - 1 <= cy and cy <= b1 + 1 and c1 < top:\n"
         "                z = max(z, c1 + tips)\n";
  }
  return s;
}

Result<std::string> affordance(const std::string& query) {
  std::smatch m;
  static const std::regex above("a point (\\d+)cm above the (.+)");
  static const std::regex below_top("a point (\\d+)cm below the top of the (.+)");
  static const std::regex height("a point at (\\d+)% of the height of the (.+)");
  static const std::regex over_grasp("a point (\\d+)cm above the grasp point at (\\d+)% of the height of the (.+)");
  static const std::regex place("a point that puts the bottom of the (.+) (\\d+)cm above the (.+?)"
                                "(?:, (\\d+)cm to the (left|right|front|back) of (?:its center|the (.+)))?");
  static const std::regex handle("the (front of the )?handle of the (.+)");
  static const std::regex pull("a point (\\d+)cm in front of the handle of the (.+)");
  static const std::regex close("a point at the height of the handle of the (.+), (\\d+)cm in front of the other handles");
  static const std::regex edge("a point (\\d+)cm from the (front|back|left|right) edge of the table, in line with the (.+)");
  static const std::regex beside("a point that puts the (.+) (\\d+)cm (in front of|behind|to the left of|to the right of) the (.+)");
  if (std::regex_match(query, m, place)) {
    // Keep the held object's offset from the gripper so that its bottom, not
    // the gripper, ends up at the height asked for.
    const std::string held = m[1], h = m[2], target = m[3];
    std::string s = entity(m[6].matched ? std::string(m[6]) : target);
    if (m[6].matched && target == "table")  // "above the table, 15cm to the front of the saucepan"
      s += "table = parse_query_obj('table')\n(tx0, ty0, tz0), (tx1, ty1, tz1) = table.aabb\ntop = tz1\n";
    if (!m[6].matched && target.ends_with("drawer")) {
      // Into an open drawer: the middle of the part out of the cabinet,
      // between the carcass's front (a closed drawer's face: its front less
      // its handle's depth) and the inside of the drawer's own front (its
      // face less a panel's thickness, 2 cm); low, over its floor.
      const std::string v = var(target);
      s += std::string(kDrawerAxis) + kFrontOfBox + kLeastFront + "own_depth = 0\nif " + v +
           ".handle_aabb is not None:\n    own_depth = " + v + ".handle_depth_cm\n"
           "along = ((front - sg * front_depth / res) + (fr - sg * (own_depth + 2) / res)) / 2\n" + kAlongToXY +
           "top = z0 + 1 / index2cm(1, 'z')\n";
    }
    const std::string hv = "held_" + var(held);
    s += hv + " = parse_query_obj(" + q(held) + ")\n(hx0, hy0, hz0), (hx1, hy1, hz1) = " + hv + ".aabb\n";
    const bool off_centre = m[4].matched && !m[6].matched && target != "table" && !target.ends_with("drawer");
    const bool set_down_beside = m[6].matched && target == "table" && m[4].matched;  // on the table beside another
    if (off_centre) s += "ox, oy = cx, cy\n";
    if (set_down_beside) {
      // Set down beside another object: "Ncm to the right of the plate" is
      // the gap between their facing sides (x grows to the front, y to the
      // right), whatever the two sizes — from the plate's middle, a pudding
      // 8 cm off a 13 cm plate stood on its rim and one 19 cm off missed
      // LIBERO's "right of the plate" region.
      const std::string cm = m[4], dir = m[5];
      if (dir == "left") s += "cy = y0 - (hy1 - hy0) / 2 - cm2index(" + cm + ", 'y')\n";
      if (dir == "right") s += "cy = y1 + (hy1 - hy0) / 2 + cm2index(" + cm + ", 'y')\n";
      if (dir == "front") s += "cx = x1 + (hx1 - hx0) / 2 + cm2index(" + cm + ", 'x')\n";
      if (dir == "back") s += "cx = x0 - (hx1 - hx0) / 2 - cm2index(" + cm + ", 'x')\n";
    } else {
      s += shift(m[4], m[5]);
    }
    // An offset from the target's centre keeps the held object's footprint
    // over the target's, 1 cm in from its edge: a bowl as wide as the plate
    // goes on its middle (off by 5 cm it rests on the rim, not on the plate).
    if (off_centre)
      s += "room_x = max(0, ((x1 - x0) - (hx1 - hx0)) / 2 - 1 / index2cm(1, 'x'))\n"
           "room_y = max(0, ((y1 - y0) - (hy1 - hy0)) / 2 - 1 / index2cm(1, 'y'))\n"
           "cx = min(max(cx, ox - room_x), ox + room_x)\ncy = min(max(cy, oy - room_y), oy + room_y)\n";
    s += "gx, gy, gz = parse_query_obj('gripper').position\n"
         "cx = cx + (gx - (hx0 + hx1) / 2)\ncy = cy + (gy - (hy0 + hy1) / 2)\n"
         "z = top + cm2index(" + h + ", 'z') + (gz - hz0)\n";
    if (set_down_beside) {
      // The palm, 20 cm long across the jaws, reaches back over what the
      // object is set down beside (a mug standing on the plate): released up
      // to 6 cm higher, then further out 1 cm at a time up to 10 cm, the
      // first spot whose palm clears everything taller than its underside.
      const std::string dir = m[5];
      const std::string step = dir == "left" ? "0, -1" : dir == "right" ? "0, 1" : dir == "front" ? "1, 0" : "-1, 0";
      s += "hand = parse_query_obj('gripper')\n"
           "rx, ry, rz = index2cm(1, 'x'), index2cm(1, 'y'), index2cm(1, 'z')\n"
           "ax, ay = np.sin(0 - hand.yaw), np.cos(hand.yaw)\n"
           "pl, pw = hand.palm_length_cm / 2 + 0.5, hand.palm_width_cm / 2 + 0.5\n"
           "ex, ey = abs(ax) * pl + abs(ay) * pw, abs(ay) * pl + abs(ax) * pw\n"
           "others = []\n"
           "for name in objects:\n"
           "    if name != " + hv + ".name:\n"
           "        n = detect(name, missing_ok=True)\n"
           "        if n is not None:\n"
           "            others.append(n)\n"
           "sx, sy = " + step + "\n"
           "found = None\n"
           "for extra in range(11):\n"
           "    for lift in range(7):\n"
           "        if found is None:\n"
           "            px, py = cx * rx + extra * sx, cy * ry + extra * sy\n"
           "            under = z + (hand.palm_height_cm + lift) / rz\n"
           "            clear = True\n"
           "            for n in others:\n"
           "                (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
           "                if c1 + 1 > under and abs((a0 + a1) * rx / 2 - px) < ex + (a1 - a0 + 1) * rx / 2 and abs((b0 + b1) * ry / 2 - py) < ey + (b1 - b0 + 1) * ry / 2:\n"
           "                    clear = False\n"
           "            if clear:\n"
           "                found = [extra, lift]\n"
           "if found is not None:\n"
           "    cx, cy, z = cx + found[0] * sx / rx, cy + found[0] * sy / ry, z + found[1] / rz\n";
    }
    return s + kPointEnd;
  }
  if (std::regex_match(query, m, over_grasp))
    return grasp_point(m[3], m[2]) + "z = top + cm2index(" + std::string(m[1]) + ", 'z')\n" + kPointEnd;
  if (std::regex_match(query, m, above)) return entity(m[2]) + "z = top + cm2index(" + std::string(m[1]) + ", 'z')\n" + kPointEnd;
  if (std::regex_match(query, m, below_top))
    return entity(m[2]) + "z = max(bottom, top - cm2index(" + std::string(m[1]) + ", 'z'))\n" + kPointEnd;
  if (std::regex_match(query, m, height)) return grasp_point(m[2], m[1]) + kPointEnd;
  if (std::regex_match(query, m, handle))
    return entity(std::string(m[1].matched ? "front of the " : "") + "handle of the " + std::string(m[2])) + "z = top\n" + kPointEnd;
  static const std::regex handle_approach("a point (\\d+)cm from the handle of the (.+)");
  if (std::regex_match(query, m, handle_approach))  // in front of the bar to pinch it, above the gap to hook into it
    return entity("handle of the " + std::string(m[2])) + "z = top\nif pinch:\n    along = along + sg * " + std::string(m[1]) +
           " / res\nelse:\n    z = top + cm2index(" + std::string(m[1]) + ", 'z')\n" + kAlongToXY + kPointEnd;
  static const std::regex back("a point (\\d+)cm back from the gripper");
  if (std::regex_match(query, m, back))  // against the way the fingers point: out of a pinch, up from a hook
    return "hand = parse_query_obj('gripper')\ncx, cy, z = hand.position\na = hand.normal\n"
           "cx = cx - " + std::string(m[1]) + " * a[0] / index2cm(1, 'x')\ncy = cy - " + std::string(m[1]) +
           " * a[1] / index2cm(1, 'y')\nz = z - " + std::string(m[1]) + " * a[2] / index2cm(1, 'z')\n"
           "cx, cy, z = int(round(cx)), int(round(cy)), int(round(z))\n" + kPointEnd;
  if (std::regex_match(query, m, pull))
    return entity("handle of the " + std::string(m[2])) + "along = along + sg * " + std::string(m[1]) + " / res\n" +
           kAlongToXY + "z = top\n" + kPointEnd;
  if (std::regex_match(query, m, close)) {
    // A closed drawer's handle sticks out least: the drawers' smallest front.
    const std::string d = m[1], cm = m[2];
    return entity("front of the handle of the " + d) + kLeastFront + "along = front + sg * (1.5 + " + cm + ") / res\n" +
           kAlongToXY + "z = top\n" + kPointEnd;
  }
  if (std::regex_match(query, m, edge)) {
    const std::string cm = m[1], side = m[2], o = m[3];
    std::string s = entity(o) + "table = parse_query_obj('table')\n(tx0, ty0, tz0), (tx1, ty1, tz1) = table.aabb\n";
    if (side == "front") s += "cx = tx1 - cm2index(" + cm + ", 'x')\n";
    if (side == "back") s += "cx = tx0 + cm2index(" + cm + ", 'x')\n";
    if (side == "left") s += "cy = ty0 + cm2index(" + cm + ", 'y')\n";
    if (side == "right") s += "cy = ty1 - cm2index(" + cm + ", 'y')\n";
    return s + "z = (top + bottom) / 2\n" + kPointEnd;
  }
  if (std::regex_match(query, m, beside)) {
    // Where the object's centre goes for it to stand `cm` clear of the
    // other's box on that side (x grows to the front, y to the right).
    const std::string o = m[1], cm = m[2], rel = m[3], anchor = m[4], v = "moved_" + var(o);
    std::string s = entity(anchor) + v + " = parse_query_obj(" + q(o) + ")\n(hx0, hy0, hz0), (hx1, hy1, hz1) = " + v + ".aabb\n";
    const bool along_x = rel == "in front of" || rel == "behind";
    if (rel == "in front of") s += "cx = x1 + (hx1 - hx0) / 2 + cm2index(" + cm + ", 'x')\n";
    if (rel == "behind") s += "cx = x0 - (hx1 - hx0) / 2 - cm2index(" + cm + ", 'x')\n";
    if (rel == "to the left of") s += "cy = y0 - (hy1 - hy0) / 2 - cm2index(" + cm + ", 'y')\n";
    if (rel == "to the right of") s += "cy = y1 + (hy1 - hy0) / 2 + cm2index(" + cm + ", 'y')\n";
    // Along the other's side, the spot where the object's footprint keeps
    // most room from what stands there (up to 3 cm; nearer the other's
    // middle on a tie): a cream cheese box beside the stove's front.
    const std::string u = along_x ? "cy" : "cx", lo = along_x ? "y0" : "x0", hi = along_x ? "y1" : "x1";
    s += "ha, hb = (hx1 - hx0) / 2, (hy1 - hy0) / 2\n"
         "others = []\n"
         "for name in objects:\n"
         "    if name != " + v + ".name and name != " + var(anchor) + ".name:\n"
         "        n = detect(name, missing_ok=True)\n"
         "        if n is not None and n.aabb[1][2] > hz0 and n.aabb[0][2] < hz1:\n"
         "            others.append(n)\n"
         "best = None\nbest_score = 0\nmiddle = " + u + "\n"
         "for k in range(21):\n"
         "    t = " + lo + " + (" + hi + " - " + lo + ") * k / 20\n"
         "    px, py = " + (along_x ? "cx, t" : "t, cy") + "\n"
         "    gap = 3 / index2cm(1, 'x')\n"
         "    for n in others:\n"
         "        (a0, b0, c0), (a1, b1, c1) = n.aabb\n"
         "        gap = min(gap, max(a0 - (px + ha), (px - ha) - a1, b0 - (py + hb), (py - hb) - b1))\n"
         "    score = gap - abs(t - middle) / 100\n"
         "    if best is None or score > best_score:\n"
         "        best = t\n"
         "        best_score = score\n"
         + u + " = best\n"
         "cx, cy = int(round(cx)), int(round(cy))\n";
    return s + "z = int(round((hz0 + hz1) / 2))\n" + kPointEnd;
  }
  return unsupported(LmpKind::affordance, query);
}

/// parse_query_obj: a scene name, the gripper, "open drawer", or
/// "<head> <relation> the <anchor>" resolved from detections.
Result<std::string> parse_query(const std::string& query) {
  std::smatch m;
  static const std::regex rel("(.+?) (to the left of|to the right of|in front of|behind|next to|on top of|in) the (.+)");
  if (query == "open drawer") {
    // The drawer that sticks out furthest along the way the drawers slide out.
    return std::string(kDrawerAxis) +
           "best = None\nbest_front = 0\nfor d in drawers:\n"
           "    (x0, y0, z0), (x1, y1, z1) = d.aabb\n" +
           indent(kFrontOfBox) +
           "    if best is None or sg * fr > sg * best_front:\n"
           "        best = d\n"
           "        best_front = fr\n"
           "ret_val = best\n";
  }
  // Of the objects named <head>..., the detection with the smallest score.
  // References with no single anchor: between two objects, at the table's centre, the leftmost/rightmost.
  static const std::regex between("(.+?) between the (.+?) and the (.+)");
  static const std::regex centre("(.+?) at the table centre");
  static const std::regex side("(.+?) on the (left|right) side");
  // Candidates the camera cannot see now (the arm in front of one) are
  // skipped; with none in view, detecting the first says so.
  auto best_of = [](const std::string& head, const std::string& setup, const std::string& score) {
    return setup + "best = None\nbest_score = 0\nfirst = None\nfor name in objects:\n"
           "    if name.startswith(" + q(head + " ") + ") or name == " + q(head) + ":\n"
           "        if first is None:\n"
           "            first = name\n"
           "        o = detect(name, missing_ok=True)\n"
           "        if o is not None:\n"
           "            score = " + score + "\n"
           "            if best is None or score < best_score:\n"
           "                best = o\n"
           "                best_score = score\n"
           "if best is None and first is not None:\n"
           "    best = detect(first)\n"
           "ret_val = best\n";
  };
  if (std::regex_match(query, m, between))
    return best_of(m[1], "a = parse_query_obj(" + q(m[2]) + ")\nb = parse_query_obj(" + q(m[3]) + ")\n",
                   "((o.position[0] - (a.position[0] + b.position[0]) / 2) ** 2 + "
                   "(o.position[1] - (a.position[1] + b.position[1]) / 2) ** 2) ** 0.5");
  if (std::regex_match(query, m, centre)) return best_of(m[1], "", "(o.position[0] ** 2 + o.position[1] ** 2) ** 0.5");
  if (std::regex_match(query, m, side))
    return best_of(m[1], "", m[2] == "left" ? "o.position[1]" : "0 - o.position[1]");
  if (std::regex_match(query, m, rel)) {
    const std::string head = m[1], relation = m[2], anchor = m[3];
    // score: smaller is better. x grows to the front, y to the right.
    std::string score;
    if (relation == "to the left of") score = "o.position[1] - a.position[1]";
    else if (relation == "to the right of") score = "a.position[1] - o.position[1]";
    else if (relation == "in front of") score = "a.position[0] - o.position[0]";
    else if (relation == "behind") score = "o.position[0] - a.position[0]";
    // On top of: close in xy, its bottom at the anchor's top (higher up is
    // not better: a bowl on a cabinet 20 cm up is not on a cookie box 30 cm
    // away); in: closest to the container's centre.
    else if (relation == "on top of")
      score = "((o.position[0] - a.position[0]) ** 2 + (o.position[1] - a.position[1]) ** 2) ** 0.5 + "
              "abs(o.aabb[0][2] - a.aabb[1][2])";
    else if (relation == "in")
      score = "((o.position[0] - a.position[0]) ** 2 + (o.position[1] - a.position[1]) ** 2 + (o.position[2] - a.position[2]) ** 2) ** 0.5";
    else score = "((o.position[0] - a.position[0]) ** 2 + (o.position[1] - a.position[1]) ** 2) ** 0.5";
    return best_of(head, "a = parse_query_obj(" + q(anchor) + ")\n", score);
  }
  const std::string v = var(query);
  return v + " = detect(" + q(query) + ")\nret_val = " + v + "\n";
}

/// "the grasp orientation of the <object>" or "... of the left|right rim of
/// the <object>": the hand pointing down, its jaws across the object's
/// narrow side when they fit it, else across its wall at the left or right
/// rim (along y); of the two headings that do, the one nearer the hand's own.
Result<std::string> rotation(const std::string& query) {
  std::smatch m;
  static const std::regex grasp("the grasp orientation of the (?:(left|right) rim of the )?(.+)");
  static const std::regex top("the grasp orientation of the top of the (.+)");
  static const std::regex turned("the orientation turned (\\d+) degrees (counterclockwise|clockwise)");
  // Of the two headings a pair of jaws has (yaw and yaw + pi), the one nearer the hand's own.
  static const std::string unwrap = nearest_hand_heading("yaw");
  static const std::string fill =
      "rotation_map = get_empty_rotation_map()\nrotation_map[:, :, :] = euler2quat(0, 0, yaw)\nret_val = rotation_map\n";
  if (std::regex_match(query, m, top)) {
    // The jaws across the narrow side of the object's top (a knob's grip above its base).
    const std::string o = m[1], v = var(o);
    return v + " = parse_query_obj(" + q(o) + ")\nhand = parse_query_obj('gripper')\nyaw = " + v +
           ".top_narrow_yaw - np.pi / 2\n" + unwrap + fill;
  }
  static const std::regex take_handle("the orientation to take the handle of the (.+)");
  if (std::regex_match(query, m, take_handle)) {
    // A pinch: the fingers level, pointing into the front, the jaws closing
    // up and down on the bar. A hook: pointing down, the heading kept.
    return entity("handle of the " + std::string(m[1])) + "hand = parse_query_obj('gripper')\nyaw = hand.yaw\n" + unwrap +
           "rotation_map = get_empty_rotation_map()\nrotation_map[:, :, :] = euler2quat(0, 0, yaw)\n"
           "if pinch:\n"
           "    heading = (0 if sg > 0 else np.pi) if ax == 0 else (np.pi / 2 if sg > 0 else -np.pi / 2)\n"
           "    rotation_map[:, :, :] = euler2quat(np.pi / 2, 0, heading + np.pi / 2)\n"
           "ret_val = rotation_map\n";
  }
  if (std::regex_match(query, m, turned))  // the wrist turned about the vertical from where it is now
    return "hand = parse_query_obj('gripper')\nyaw = hand.yaw " + std::string(m[2] == "clockwise" ? "-" : "+") + " " +
           std::string(m[1]) + " * np.pi / 180\n" + fill;
  if (!std::regex_match(query, m, grasp)) return unsupported(LmpKind::rotation, query);
  const std::string o = m[2], v = var(o);
  std::string s = v + " = parse_query_obj(" + q(o) + ")\nhand = parse_query_obj('gripper')\nyaw = 0\n";
  if (!m[1].matched)
    s += "if " + too_wide(v) + ":\n" + indent(wall_choice(v)) +
         "    if side >= 2:\n        yaw = np.pi / 2\n"  // a front or back wall: jaws along x
         "else:\n" +
         indent("(x0, y0, z0), (x1, y1, z1) = " + v + ".aabb\ncx, cy = (x0 + x1) / 2, (y0 + y1) / 2\ntop = z1\n" +
                grasp_heading(v) + "yaw = gyaw - np.pi / 2\n");
  // Closed jaws are not about to grasp (a press, a push): they keep their heading.
  s += "if get_empty_gripper_map()[0, 0, 0] < 0.5:\n    yaw = hand.yaw\n";
  return s + unwrap + fill;
}

}  // namespace

Result<std::string> low_level_program(LmpKind kind, std::string_view raw) {
  const std::string query = normalise(raw);
  if (query.find('\'') != std::string::npos || query.find('\\') != std::string::npos)
    return make_error(ErrorCode::unsupported_instruction, "query contains quotes: '" + query + "'");
  std::smatch m;
  switch (kind) {
    case LmpKind::parse_query_obj: return parse_query(query);
    case LmpKind::affordance: return affordance(query);
    case LmpKind::rotation: return rotation(query);
    case LmpKind::velocity: {
      static const std::regex speed("(\\d+)% speed everywhere");
      if (std::regex_match(query, m, speed))
        return "velocity_map = get_empty_velocity_map()\nvelocity_map[:, :, :] = " + std::string(m[1]) +
               " / 100\nret_val = velocity_map\n";
      break;
    }
    case LmpKind::gripper: {
      if (query == "open everywhere" || query == "close everywhere")
        return "gripper_map = get_empty_gripper_map()\ngripper_map[:, :, :] = " + std::string(query[0] == 'o' ? "1" : "0") +
               "\nret_val = gripper_map\n";
      // Open to pinch a handle's bar (3 cm wider than it is high: the lower
      // finger stays clear of the face below), closed to hook in behind it.
      static const std::regex ready("ready to take the handle of the (.+)");
      if (std::regex_match(query, m, ready))
        return entity("handle of the " + std::string(m[1])) +
               "hand = parse_query_obj('gripper')\ngripper_map = get_empty_gripper_map()\ngripper_map[:, :, :] = 0\nif pinch:\n"
               "    gripper_map[:, :, :] = min(1, max(0.5, (bar + 3) / hand.max_opening_cm))\nret_val = gripper_map\n";
      // Letting go of a handle: a hand pointing sideways pinches it and
      // opens; one pointing down hooks it and stays closed.
      if (query.starts_with("let go of the handle of the "))
        return "hand = parse_query_obj('gripper')\ngripper_map = get_empty_gripper_map()\ngripper_map[:, :, :] = 0\n"
               "if hand.normal[2] > -0.7:\n    gripper_map[:, :, :] = 1\nret_val = gripper_map\n";
      // Jaws opened 3 cm wider than the object's narrow side (5 cm across a
      // wall), so they pass between it and its neighbours; never under half
      // open, which still reads as open.
      static const std::regex fit("open to fit the (.+)");
      if (std::regex_match(query, m, fit)) {
        const std::string o = m[1], v = var(o);
        return v + " = parse_query_obj(" + q(o) + ")\nhand = parse_query_obj('gripper')\nwidth = " + v +
               ".narrow_cm + 3\nif " + too_wide(v) + ":\n    width = " + kWallJawsCm + "\n"
               "gripper_map = get_empty_gripper_map()\n"
               "if gripper_map[0, 0, 0] >= 0.5:\n"  // open now (closed jaws stay closed: a press, a push)
               "    gripper_map[:, :, :] = min(1, max(0.5, width / hand.max_opening_cm))\nret_val = gripper_map\n";
      }
      break;
    }
    default: break;
  }
  return unsupported(kind, query);
}

Result<std::string> composer_program(std::string_view raw) {
  const std::string line = normalise(raw);
  if (line.find('\'') != std::string::npos || line.find('\\') != std::string::npos)
    return make_error(ErrorCode::unsupported_instruction, "plan line contains quotes: '" + line + "'");
  std::smatch m;
  static const std::regex approach(kApproach);
  static const std::regex grasp(kGrasp);
  static const std::regex up(kUp);
  static const std::regex carry(kCarry);
  static const std::regex to_handle("move to the (front of the )?handle of the (.+)");
  static const std::regex pull(kPull);
  static const std::regex push_closed(kPushClosed);
  static const std::regex press(kPress);
  static const std::regex slide(kSlide);
  static const std::regex turn(kTurn);

  if (line == "open gripper" || line == "close gripper")
    return std::string(kGripperMovable) + "gripper_map = get_gripper_map('" + (line[0] == 'o' ? "open" : "close") +
           " everywhere')\n" + execute_line(false, false, true);
  if (line == "back to default pose") return std::string("reset_to_default_pose()\n");
  if (std::regex_match(line, m, approach)) {
    // Above a whole object the wrist turns to the grasp's heading and the
    // jaws open to fit it before the descent.
    const std::string o = m[2];
    if (!whole_object(o)) return move_to("a point " + std::string(m[1]) + "cm above the " + o, "");
    // Over the grasp point, not the object's middle, so that the descent is
    // straight down: a slanted one from over the middle met a bowl's rim
    // with the outer finger and tipped the bowl. (Maps are read again at
    // each execute, from what the camera sees then: a pre-grasp just above
    // the object, where the hand hides it, moved a can's grasp by a centimetre.)
    return std::string(kGripperMovable) + "affordance_map = get_affordance_map('a point " + std::string(m[1]) +
           "cm above the grasp point at 50% of the height of the " + o + "')\nrotation_map = get_rotation_map('the grasp orientation of the " + o +
           "')\ngripper_map = get_gripper_map('open to fit the " + o +
           "')\nexecute(movable, affordance_map=affordance_map, rotation_map=rotation_map, gripper_map=gripper_map)\n";
  }
  if (std::regex_match(line, m, grasp)) {
    // Descend slowly to the grasp point, then close there (VoxPoser's
    // "close gripper" at the end effector's own voxel).
    // A bowl is taken by one wall (jaws across it), which tolerates a
    // centimetre of perception error that a grasp around the whole bowl does not.
    const std::string part = m[3].matched ? std::string(m[3]) + " rim of the " : "";
    return move_to("a point at " + std::string(m[2]) + "% of the height of the " + part + std::string(m[1]), "50",
                   "the grasp orientation of the " + part + std::string(m[1])) +
           "gripper_map = get_gripper_map('close everywhere')\n" + execute_line(false, false, true);
  }
  if (std::regex_match(line, m, up)) return move_to("a point " + std::string(m[1]) + "cm above the gripper", m[2]);
  if (std::regex_match(line, m, carry)) {
    std::string a = "a point that puts the bottom of the " + std::string(m[1]) + " " + std::string(m[4]) + "cm above the " +
                    std::string(m[3]);
    if (m[5].matched) a += ", " + std::string(m[5]) + "cm to the " + std::string(m[6]) + " of " + std::string(m[7]);
    return move_to(a, m[8]);
  }
  static const std::regex handle_approach(kHandleApproach);
  if (std::regex_match(line, m, handle_approach)) {
    const std::string h = "handle of the " + std::string(m[2]);
    return std::string(kGripperMovable) + "affordance_map = get_affordance_map('a point " + std::string(m[1]) + "cm from the " +
           h + "')\nrotation_map = get_rotation_map('the orientation to take the " + h +
           "')\ngripper_map = get_gripper_map('ready to take the " + h +
           "')\nexecute(movable, affordance_map=affordance_map, rotation_map=rotation_map, gripper_map=gripper_map)\n";
  }
  static const std::regex release_handle(kReleaseHandle);
  if (std::regex_match(line, m, release_handle))
    return std::string(kGripperMovable) + "gripper_map = get_gripper_map('let go of the handle of the " + std::string(m[1]) +
           "')\n" + execute_line(false, false, true);
  static const std::regex back(kBack);
  if (std::regex_match(line, m, back)) return move_to("a point " + std::string(m[1]) + "cm back from the gripper", m[2]);
  if (std::regex_match(line, m, to_handle))
    return move_to("the " + std::string(m[1].matched ? "front of the " : "") + "handle of the " + std::string(m[2]), "50");
  if (std::regex_match(line, m, pull))
    return move_to("a point " + std::string(m[2]) + "cm in front of the handle of the " + std::string(m[1]),
                   m[3].matched ? std::string(m[3]) : "30");
  if (std::regex_match(line, m, push_closed))
    return move_to("a point at the height of the handle of the " + std::string(m[1]) + ", " + std::string(m[2]) +
                       "cm in front of the other handles",
                   m[3].matched ? std::string(m[3]) : "30");
  if (std::regex_match(line, m, press))
    return move_to("a point " + std::string(m[2]) + "cm above the " + std::string(m[1]), m[3].matched ? std::string(m[3]) : "20");
  if (std::regex_match(line, m, turn)) {
    // Down to the knob's top with the jaws across it, close, turn the wrist
    // in place, let go.
    const std::string o = m[1];
    return move_to("a point 0cm below the top of the " + o, "40", "the grasp orientation of the top of the " + o) +
           "gripper_map = get_gripper_map('close everywhere')\n" + execute_line(false, false, true) +
           "rotation_map = get_rotation_map('the orientation turned " + std::string(m[3]) + " degrees " + std::string(m[2]) +
           "')\nexecute(movable, rotation_map=rotation_map)\n"
           "gripper_map = get_gripper_map('open everywhere')\n" + execute_line(false, false, true);
  }
  // Object-centric: the pushed object is the movable; the executor pushes it to the point.
  auto push = [](const std::string& o, const std::string& point) {
    return "movable = parse_query_obj(" + q(o) + ")\naffordance_map = get_affordance_map(" + q(point) + ")\n"
           "velocity_map = get_velocity_map('40% speed everywhere')\n" +
           execute_line(true, true, false);
  };
  static const std::regex slide_beside(kSlideBeside);
  if (std::regex_match(line, m, slide_beside))
    return push(m[1], "a point that puts the " + std::string(m[1]) + " " + std::string(m[2]) + "cm " + std::string(m[3]) + " the " +
                          std::string(m[4]));
  if (std::regex_match(line, m, slide))
    return push(m[1], "a point " + std::string(m[2]) + "cm from the " + std::string(m[3]) + " edge of the table, in line with the " +
                          std::string(m[1]));
  return make_error(ErrorCode::unsupported_instruction, "the offline planner cannot write a composer program for '" + line + "'");
}

}  // namespace vireskill::planning::detail
