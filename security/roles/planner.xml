<!-- Role 'planner': the planner component: the only component that may write the robot's program (components/planner). Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/planner/path</topic>
          <topic>lamina/robot/program</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/sampler/pairs</topic>
          <topic>lamina/registration/result</topic>
          <topic>lamina/registration/tool_calibration</topic>
          <topic>lamina/volume/info</topic>
          <topic>lamina/volume/chunks</topic>
          <topic>lamina/operator/command</topic>
      </topics></subscribe>
</allow_rule>
