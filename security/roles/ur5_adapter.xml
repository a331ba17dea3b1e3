<!-- Role 'ur5_adapter': the UR5 adapter: the only writer of the robot's state; reads its program, the operator's commands and stops. Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/robot/state</topic>
          <topic>lamina/robot/motion_status</topic>
          <topic>lamina/robot/contact</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/robot/program</topic>
          <topic>lamina/operator/command</topic>
          <topic>lamina/safety/stop</topic>
      </topics></subscribe>
</allow_rule>
