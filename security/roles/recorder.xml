<!-- Role 'recorder': the flight recorder (`lamina record`, `lamina run --record`): it reads every
     Lamina topic, the raw volumes included, and writes none. Wrapped into a signed grant by
     scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <subscribe><topics><topic>lamina/*</topic></topics></subscribe>
</allow_rule>
