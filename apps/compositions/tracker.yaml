# The NDI adapter against the simulator on a stable pty link:
#   lamina sim ndi --link /tmp/lamina_ndi0 &
#   lamina run apps/compositions/tracker.yaml
#   lamina echo lamina/tracker/tool_pose
# A real Polaris: set device to /dev/ttyUSB0 (and rom paths to the tools' .rom files);
# a Vega: transport: tcp, host: <address>, port: 8765.
participant_profile: loopback
components:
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
        - {tool_id: M_P, rom: "builtin:M_P"}
