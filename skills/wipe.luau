-- wipe(W, S): with the wiper W in hand, come down onto the surface S and rub it with eight
-- 10 cm strokes, then lift.
-- wipe(S): wipe the surface S with the wiper in hand; with none in hand, first fetch the wiper
-- nearest to S (come down on it, grasp it, lift it).
-- wipe(X) for an X that is not a surface is not a goal this skill plans for: it declines, and the
-- robot falls back to the straight line toward X.
local g = goal()
local w, s
if g.target then
  w = object(g.object)
  s = object(g.target)
  assert(w and w.wiper, "wipe(W, S) needs a wiper W")
  assert(s and s.surface, "wipe(W, S) needs a surface S")
else
  s = object(g.object)
  if not (s and s.surface) then
    decline(g.object .. " is not a surface to wipe; wipe(W, S) names the wiper and the surface")
  end
  local held = ee().held and object(ee().held)
  if held and held.wiper then
    w = held
  elseif held then
    decline("the hand holds " .. held.id .. ", not a wiper")
  else
    local best = math.huge
    for _, id in ipairs(objects()) do
      local o = object(id)
      if o.wiper and o.graspable and id ~= s.id then
        local d = norm(sub(o.position, s.position))
        if d < best then
          w, best = o, d
        end
      end
    end
    if not w then
      decline("no wiper in the scene to wipe " .. s.id .. " with")
    end
    move_to(w.id, 0, 0, w.size.z / 2 + 0.08)
    move_to(w.id, 0, 0, 0)
    grasp()
    move_to("world", w.position.x, w.position.y, w.position.z + 0.15)
  end
end
local z = s.size.z / 2 + w.size.z / 2 + 0.005
move_to(s.id, 0, 0, z + 0.08)
move_to(s.id, 0, 0, z)
for k = 1, 8 do
  local dx = (k % 2 == 1) and 0.05 or -0.05
  move_to(s.id, dx, 0, z)
end
move_to(s.id, 0, 0, z + 0.08)
