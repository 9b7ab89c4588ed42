<?xml version="1.0" encoding="UTF-8" ?>
<!-- QoS of every WPCA topic (DESIGN.md §3; idl/README.md lists which topic
     uses which profile). Fast DDS 2.9 profile format. Readers and writers of
     one topic use the same profile name. Memory is DYNAMIC: the types are
     bounded for interoperability, and their bounds (a 2 Mpx depth frame, a
     4096-belief reply) are far above a typical sample; preallocating every
     history slot at the bound would take gigabytes.

     Resource limits of 0 mean "unlimited" in Fast DDS; beliefs are keyed by
     (robot, id) and a store holds up to 100k+ of them, so max_instances must
     not stay at the default of 10. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="wpca.participant">
      <rtps>
        <name>wpca</name>
      </rtps>
    </participant>

    <!-- Depth frames and WP sets: the lockstep cycle needs the frame it asked
         for (reliable, keep-last 1); a restarted reader gets the latest one. -->
    <data_writer profile_name="wpca.frames">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="wpca.frames">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>

    <!-- Beliefs: keyed by (robot, id); a late joiner gets the current set. -->
    <data_writer profile_name="wpca.beliefs">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="wpca.beliefs">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>

    <!-- Shape queries and replies, actions and results, plan status,
         announcements: reliable; keep the last 64 per key (a client sending
         several requests at once loses none). -->
    <data_writer profile_name="wpca.requests">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>VOLATILE</kind></durability>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="wpca.requests">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>VOLATILE</kind></durability>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>

    <!-- State that a late joiner needs: the last sample per key. -->
    <data_writer profile_name="wpca.state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="wpca.state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
    <!-- Belief-set transfers (issue 10): every chunk arrives, in order
         (reliable, keep-all). The sender keeps at most the request's window
         of chunks unacknowledged (BeliefSetAck), so the history stays small;
         64 per requester (16 at once) bound it should a sender misbehave
         (the writer then blocks). -->
    <data_writer profile_name="wpca.transfer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>16</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>VOLATILE</kind></durability>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>5</sec></max_blocking_time></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="wpca.transfer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <durability><kind>VOLATILE</kind></durability>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
