#include "raw_endpoint.hpp"

namespace lamina::bench {

fdds::DataWriterQos writer_qos_from_profile(fdds::Publisher* publisher, const std::string& name) {
  fdds::DataWriterQos q;
  if (publisher->get_datawriter_qos_from_profile(name, q) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw core::DdsError("no data writer profile '" + name + "' in the QoS file");
  }
  return q;
}

fdds::DataReaderQos reader_qos_from_profile(fdds::Subscriber* subscriber, const std::string& name) {
  fdds::DataReaderQos q;
  if (subscriber->get_datareader_qos_from_profile(name, q) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw core::DdsError("no data reader profile '" + name + "' in the QoS file");
  }
  return q;
}

}  // namespace lamina::bench
