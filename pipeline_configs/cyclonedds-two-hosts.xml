<?xml version="1.0" encoding="UTF-8" ?>
<!-- Two (or more) lab machines on one subnet: acquisition on 192.168.10.11
     (dds_acquire.yaml), estimation on 192.168.10.12 (dds_estimate.yaml).
     Copy to each machine, set NetworkInterface to that machine's address
     on the lab network, list every machine under Peers, and
       export CYCLONEDDS_URI=file:///path/to/cyclonedds-two-hosts.xml
     Discovery is unicast to the peers (lab switches often drop multicast);
     data goes by unicast too. tests/integration/netns_test.py runs exactly
     this, with the addresses of the network namespaces it creates. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="192.168.10.11"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <LeaseDuration>2s</LeaseDuration>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="192.168.10.11"/>
        <Peer address="192.168.10.12"/>
      </Peers>
    </Discovery>
    <Internal>
      <Watermarks>
        <WhcHigh>4MB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
