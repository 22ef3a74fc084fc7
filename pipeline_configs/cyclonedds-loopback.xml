<?xml version="1.0" encoding="UTF-8" ?>
<!-- Keeps strainflow's DDS traffic on this machine: the loopback interface,
     unicast discovery of local participants only. Tests and demos use it:
     export CYCLONEDDS_URI=file://$PWD/pipeline_configs/cyclonedds-loopback.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- A participant that dies without saying so (kill -9) is noticed
           within this, so a reliable writer stops waiting for it. -->
      <LeaseDuration>2s</LeaseDuration>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <Watermarks>
        <WhcHigh>4MB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
