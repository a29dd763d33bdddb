// SPDX-License-Identifier: BSD-3-Clause
// The blend count is one typed setting: the fitter, the sampler, the mapper (and through it
// the ParaView representation) start at rbf::kDefaultBlend, accept 1, 4 and 8, and answer
// any other value with an error that leaves the setting unchanged.
#include "Check.h"
#include "ErrorObserver.h"

#include "rbf/Blend.h"
#include "vtkRBFOctreeFitter.h"
#include "vtkRBFOctreeSampler.h"
#include "vtkRBFVolumeMapper.h"

#include "vtkNew.h"

#include <cstdio>

namespace
{
template <typename T>
void checkSetting(T* obj, const char* name)
{
  vtkNew<ErrorObserver> errors;
  obj->AddObserver(vtkCommand::ErrorEvent, errors);
  RBF_CHECK(obj->GetBlend() == rbf::blendToInt(rbf::kDefaultBlend));
  RBF_CHECK(obj->GetBlend() == 8);
  for (int good : { 1, 4, 8 })
  {
    obj->SetBlend(good);
    RBF_CHECK(obj->GetBlend() == good);
  }
  RBF_CHECK(errors->Count == 0);
  obj->SetBlend(4);
  for (int bad : { 0, 2, 3, 5, 7, 9, 16, -1 })
  {
    errors->Reset();
    obj->SetBlend(bad);
    if (errors->Count != 1 || obj->GetBlend() != 4 ||
      errors->Last.find("1, 4 or 8") == std::string::npos)
    {
      std::fprintf(stderr, "%s: SetBlend(%d): %d errors ('%s'), blend now %d\n", name, bad,
        errors->Count, errors->Last.c_str(), obj->GetBlend());
      ++rbftest::failures();
    }
  }
}
}

int main()
{
  rbf::Blend b = rbf::Blend::One;
  RBF_CHECK(rbf::blendFromInt(8, &b) && b == rbf::Blend::Eight);
  RBF_CHECK(!rbf::blendFromInt(3, &b) && b == rbf::Blend::Eight);
  RBF_CHECK(rbf::blendToInt(rbf::kDefaultBlend) == 8);

  vtkNew<vtkRBFOctreeFitter> fitter;
  vtkNew<vtkRBFOctreeSampler> sampler;
  vtkNew<vtkRBFVolumeMapper> mapper;
  checkSetting(fitter.GetPointer(), "fitter");
  checkSetting(sampler.GetPointer(), "sampler");
  checkSetting(mapper.GetPointer(), "mapper");
  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failures\n", rbftest::failures());
    return 1;
  }
  std::printf("blend setting: default 8 in the fitter, sampler and mapper; bad values refused\n");
  return 0;
}
