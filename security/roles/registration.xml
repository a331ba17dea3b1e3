<!-- Role 'registration': the registration component: fiducials, the image-to-tracker registration (its TRE at the surgeon's box) and live tool calibration on an operator's command (components/registration). Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/registration/fiducials</topic>
          <topic>lamina/registration/result</topic>
          <topic>lamina/registration/tool_calibration</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/volume/info</topic>
          <topic>lamina/volume/chunks</topic>
          <topic>lamina/tracker/tool_pose</topic>
          <topic>lamina/roi/box</topic>
          <topic>lamina/operator/command</topic>
      </topics></subscribe>
</allow_rule>
