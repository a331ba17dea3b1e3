# The volume served over DDS and received by another process, checksum-verified:
#   lamina run apps/compositions/volume.yaml                 (one process)
#   lamina run apps/compositions/volume.yaml --only volume   (one terminal or PC)
#   lamina run apps/compositions/volume.yaml --only sink     (another)
# The default source is the embedded phantom; `--set volume.source=file --set volume.path=CT.nii.gz`
# serves a real volume.
participant_profile: loopback
components:
  - name: volume
    type: volume
    params:
      source: phantom
  - name: sink
    type: volume_sink
    params:
      timeout_s: 60
