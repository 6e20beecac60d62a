# The small FE2 case the FE2 tests share (sourced): a 50 x 100 mm box of Q1 elements with a periodic
# RVE of 100 disks (linear contacts, mu = 0.5) at every Gauss point, 4 steps of 0.25, Newton to 1e-6;
# `homogeneous` is the boundary block u = t E x on every side, E = (-0.004, 0.001; 0.001, 0.002)
# (all_sides makes such blocks).
# Without $work it makes one (KEEP_WORK=DIR: that one, kept), removed at exit, and goes there.
if [ -z "${work:-}" ]; then
  work=${KEEP_WORK:-$(mktemp -d)}; [ -n "${KEEP_WORK:-}" ] || trap 'rm -rf "$work"' EXIT
  cd "$work" || exit 1
fi
fail() { echo "FAIL: $*"; exit 1; }
dem_common='    set number of particles = 100
    set minimum radius = 0.9e-3
    set maximum radius = 1.1e-3
    set seed = 1
    set loading steps = 1000'
law='      subsection Linear
        set normal stiffness = 1e5
        set tangential stiffness = 5e4
        set normal damping ratio = 0.2
        set friction = 0.5
      end'
# the RVE integration settings, shared with the fe2dem-rve runs the FE2 results are compared with
integration='      set time step = 4.5e-6
      set thickness = 2e-3'

write_rve() { # file "program lines": fe2dem-rve on the RVE of the FE2 case, output in $work/rve
  cat > "$1" <<PRM
subsection Packing
  set dimension = 2
  set number of particles = 100
  set seed = 1
end
subsection Contact law
  set law = linear
$law
end
subsection Integration
$integration
end
subsection Preparation
  set target pressure = 1e5
end
subsection Loading
$2
  set steps per increment = 1000
  set local damping = 0.1
end
subsection Output
  set folder = $work/rve
end
PRM
}

write_fe2() { # name subdivisions boundary-block [extra DEM RVE lines] [extra Output lines]; folder $work/name
  cat > "$1.prm" <<PRM
set dimension = 2
subsection Geometry
  set type = box
  set upper corner = 0.05, 0.1
  set subdivisions = $2
end
subsection Boundary conditions
$3
end
subsection Time
  set end time = 1
  set initial step = 0.25
  set maximum step = 0.25
  set growth factor = 1
  set maximum cutbacks = 2
end
subsection Newton
  set residual tolerance = 1e-6
  set displacement tolerance = 1e-6
end
subsection Material
  set model = dem rve
  subsection DEM RVE
$dem_common
${4:-}
    subsection Contact law
$law
    end
    subsection Integration
$integration
    end
  end
end
subsection Output
  set folder = $work/$1
  set fields = false
${5:-}
end
PRM
}
all_sides() { # "function" [number of sides, default 4]: the displacement on boundary ids 0 .. n - 1
  local b
  for ((b = 0; b < ${2:-4}; ++b)); do
    printf '\n  subsection Boundary %d\n    set boundary id = %d\n    set type = displacement\n    set function = %s\n  end' \
      $((b + 1)) $b "$1"
  done
}
homogeneous=$(all_sides "t*(-0.004*x + 0.001*y); t*(0.001*x + 0.002*y)")
