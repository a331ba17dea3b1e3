# DDS check between two components: run it composed (one process) or split
#   lamina run apps/compositions/probe.yaml --only sink &
#   lamina run apps/compositions/probe.yaml --only source --set source.exit_when_done=true
# The sink checks every value and exits 0 when all samples and the latched one arrived.
participant_profile: loopback
components:
  - name: source
    type: probe_source
    params:
      count: 500
      rate_hz: 500
  - name: sink
    type: probe_sink
    params:
      expect: 500
      timeout_s: 30
