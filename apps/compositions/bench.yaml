# The lab bench: every component in one process, against the UR5 and NDI simulators (or the
# real devices: change the addresses, ports and the tracker's device only).
#   lamina sim ur5 --volume phantom.nrrd --world world.json --start-running   (prints its ports)
#   lamina sim ndi --scene ndi_scene.json --link /tmp/lamina_ndi0 --world world.json \
#       --robot-rt-port PORT   (the camera sees the arm)
#   lamina run apps/compositions/bench.yaml --set ur5.rtde_port=... --set ur5.dashboard_port=... \
#       --set registration.robot_base_file=robot_base_marker.json
#   lamina operator calibrate M_P ; lamina operator register-robot   (once: writes the record)
#   lamina operator box box.json ; lamina operator rearm ; lamina operator execute
#   (or the same in the browser: the console prints "console: http://127.0.0.1:PORT/")
# The same file split one component per process: `lamina run bench.yaml --only planner`, etc.
# scripts/demo runs exactly this, with the geometry from scripts/lib/bench_scene.py.
participant_profile: loopback
components:
  - name: volume
    type: volume
    params:
      source: file
      path: out/demo/phantom/phantom.nrrd
  - name: roi
    type: roi
  - name: sampler
    type: sampler
  - name: registration
    type: registration
    params:
      # T_RN is measured live (`lamina operator register-robot`: the planner's tour, the probe
      # touching the burr at each station); until then the registration is published with
      # valid = false and the planner refuses every plan. A bench may instead set
      # T_robot_tracker (4 rows of 4, mm) from an earlier registration.
      average_frames: 20
      # The marker on the robot's base: recorded in R after each touch registration, then
      # watched for M_B moving against the robot (and usable on a later day, robot_base_file).
      robot_base_tool: M_RB
  - name: planner
    type: planner
    params:
      # No fixed TCP: every cut uses the bit's ToolCalibration, which the robot registration's
      # touches publish (the tour tilts the bit 20 degrees at its stations, so the fit finds
      # the bit's ball centre in the flange frame with T_robot_tracker). The bit's drawing
      # places the tour's stations before that; no cut uses it. (A bench without the probe may
      # set tcp_offset_mm: "x,y,z", the ball centre from an earlier calibration.)
      bit_drawing_ball_centre_mm: [0.0, 0.0, 180.0]
      # The robot registration's tour: the region of R above the patient where the arm may carry
      # the burr to its stations (the lab's setting; here ~40-100 mm above the lamina).
      tour_centre_robot_mm: [-487.0, -109.0, 260.0]
      tour_half_extent_mm: [60.0, 50.0, 30.0]
      tour_stations: 8
      tour_speed_mm_s: 50.0
      tour_dwell_s: 2.5
      tour_tilt_deg: 20.0
      margin_mm: 1.0
      layer_mm: 0.5
      burr_radius_mm: 1.5
      c_m: 0.5
  - name: ur5
    type: ur5_adapter
    params:
      host: 127.0.0.1
      # State over RTDE (UR's recommended interface since 3.5), programs to the secondary port;
      # `interface: realtime` reads the legacy 30003 stream (scripts then go on that socket).
      interface: rtde
      rtde_port: 30004
      script_port: 30002
      rt_port: 30003
      dashboard_port: 29999
      version: "5.11"
  - name: tracker
    type: ndi_adapter
    params:
      transport: serial
      device: /tmp/lamina_ndi0
      baud: 115200
      mode: bx
      rate_hz: 20
      tools:
        - {tool_id: M_B, rom: "builtin:M_B"}
        - {tool_id: M_R, rom: "builtin:M_R"}
        # The probe, pivot-calibrated live (`lamina operator calibrate M_P`, or the console).
        - {tool_id: M_P, rom: "builtin:M_P"}
        # On the robot's base (the robot registration's second way).
        - {tool_id: M_RB, rom: "builtin:M_RB"}
  - name: monitor
    type: safety_monitor
    params:
      ownership_strength: 100
      # The monitor's own path to the arm, beside the adapter's: UR's dashboard (several
      # clients allowed). A dead adapter cannot stop the arm; this can.
      dashboard_host: 127.0.0.1
      dashboard_port: 29999
      # This VM stalls 5-130 ms several times a minute (docs/reference/baseline-dds.md): two
      # 2 ms periods would stop the arm on every stall. 100 ms here; 2 periods on a real-time PC.
      state_timeout_periods: 50
      state_deadline_ms: 110
      watched_components: [volume, roi, sampler, registration, planner, ur5, tracker]
      tracked_tools: [M_B, M_R]
      # 3 Vicra periods would be 150 ms; the VM's stalls take that alone. 400 ms here.
      marker_timeout_ms: 400
      force_limit_n: 100
      # The last layer lies on the floor itself; the arm tracks it to within its repeatability
      # (UR e-Series: +-0.03 mm), so a tip 5 um under it is tracking, not a fault.
      floor_tolerance_mm: 0.03
      # No plan is active before the monitor has checked it against the floor it derives from
      # the sampler's pairs itself (R6_path_below_derived_floor).
      require_derived_floor: true
  - name: monitor_backup
    type: safety_monitor
    params:
      ownership_strength: 50
      dashboard_host: 127.0.0.1
      dashboard_port: 29999
      state_timeout_periods: 50
      state_deadline_ms: 110
      watched_components: [volume, roi, sampler, registration, planner, ur5, tracker]
      tracked_tools: [M_B, M_R]
      marker_timeout_ms: 400
      force_limit_n: 100
      floor_tolerance_mm: 0.03
      require_derived_floor: true
  - name: console
    type: console
    params:
      # The surgeon's console (components/console): `lamina run` prints its URL. Loopback
      # only unless `bind` says otherwise; port 0 picks a free port (--set console.port=8080).
      bind: 127.0.0.1
      port: 0
