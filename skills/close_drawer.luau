-- close(X) for a drawer: grasp the handle where it is now and push the drawer home.
local g = goal()
local o = object(g.object)
assert(o, "no such object")
local j = o.joint
assert(j and j.type == "prismatic", "close_drawer needs a drawer")
local h = j.handle
move_to(g.object, h.x, h.y, h.z + 0.05)
move_to(g.object, h.x, h.y, h.z)
grasp()
slide_along(g.object, j.axis, j.lower - j.value, 4)
release()
