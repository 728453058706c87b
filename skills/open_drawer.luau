-- open(X) for a drawer: approach the handle from the front, grasp it, pull to 90 % of the range.
local g = goal()
local o = object(g.object)
assert(o, "no such object")
local j = o.joint
assert(j and j.type == "prismatic", "open_drawer needs a drawer")
local h = j.handle
local a = j.axis
move_to(g.object, h.x + 0.06 * a.x, h.y + 0.06 * a.y, h.z + 0.06 * a.z)
move_to(g.object, h.x, h.y, h.z)
grasp()
slide_along(g.object, a, 0.9 * j.upper - j.value, 4)
release()
