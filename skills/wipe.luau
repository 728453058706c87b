-- wipe(W, S): with the wiper W in hand, come down onto the surface S and rub it with eight
-- 10 cm strokes, then lift.
local g = goal()
local w = object(g.object)
local s = object(g.target)
assert(w and w.wiper and s, "wipe needs a wiper in hand and a surface: wipe(WIPER, SURFACE)")
local z = s.size.z / 2 + w.size.z / 2 + 0.005
move_to(g.target, 0, 0, z + 0.08)
move_to(g.target, 0, 0, z)
for k = 1, 8 do
  local dx = (k % 2 == 1) and 0.05 or -0.05
  move_to(g.target, dx, 0, z)
end
move_to(g.target, 0, 0, z + 0.08)
