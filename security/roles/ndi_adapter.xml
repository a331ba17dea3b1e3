<!-- Role 'ndi_adapter': the NDI tracker adapter: tool poses and frames; reads nothing. Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/tracker/tool_pose</topic>
          <topic>lamina/tracker/frame</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
</allow_rule>
