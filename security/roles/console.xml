<!-- Role 'console': the operator's console and the terminal tools (`lamina operator`, `lamina echo`,
     `lamina topics`). It may send the box, operator commands, a stop and (the console only,
     besides the planner) a motion program; it may read every topic but the raw volumes. -->
<deny_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <subscribe><topics>
          <topic>lamina/volume/chunks</topic>
          <topic>lamina/roi/filtered/chunks</topic>
      </topics></subscribe>
</deny_rule>
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/roi/box</topic>
          <topic>lamina/operator/command</topic>
          <topic>lamina/safety/stop</topic>
          <topic>lamina/robot/program</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/*</topic>
      </topics></subscribe>
</allow_rule>
