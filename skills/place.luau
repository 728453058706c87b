-- place(X, T): carry X over T and let go just above its top, or inside it if T is a container
-- that is open (a closed door or drawer gets X on top). On top, anywhere will do so long as X
-- stays 2 cm clear of T's edges: the robot aims at the spot nearest the hand, not at T's middle
-- (on a small target the spot is the middle). Inside, the middle: X goes in clear of the walls
-- and of the frame of the door it passes.
local g = goal()
local x = object(g.object)
local t = object(g.target)
assert(x and t, "place needs an object and a target")
local half = x.size.z / 2
local open = (t.joint == nil) or (t.joint.value - t.joint.lower >= 0.5 * (t.joint.upper - t.joint.lower))
local reach = math.max(x.size.x, x.size.y) / 2 + 0.02
local z, hx, hy
if t.container and open then
  z, hx, hy = -t.size.z / 2 + 0.01 + half + 0.005, 0, 0
else
  z = t.size.z / 2 + half + 0.005
  hx, hy = math.max(0, t.size.x / 2 - reach), math.max(0, t.size.y / 2 - reach)
end
move_to(g.target, 0, 0, t.size.z / 2 + half + 0.1)
within(hx, hy, 0)
move_to(g.target, 0, 0, z)
within(hx, hy, 0)
release()
move_to(g.target, 0, 0, t.size.z / 2 + half + 0.1)
within(hx, hy, 0)
