<!-- Role 'volume': the volume component: serves the image (components/volume). Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/volume/info</topic>
          <topic>lamina/volume/chunks</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
</allow_rule>
